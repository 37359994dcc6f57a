"""The sensors of the load, on their own floor above the model (they import it, never back).

- :mod:`.settings`: :class:`~.settings.TelemetrySettings`, the deploy point, heading, wind,
  magnetic field, noise and target of a drop, checked like the model inputs; the one builder
  of the guided descent's inputs from them.
- :mod:`.telemetry`: the instrument models (IMU, barometer, GNSS, magnetometer, riser load)
  on the plant's truth kinematics (:mod:`parafoil_sim.model.kinematics`), and
  :class:`~.telemetry.SensorReadings`, what they report at a tick.
- :mod:`.noise`: the seeded noise of each tick.
- :mod:`.landing`: the landing summary.
"""
