"""Test helper: a drop flown offline and written as the node's topics to an MCAP file.

The plant is the one flight loop's (:class:`parafoil_sim.flight_loop.Flight`, either descent
model), the messages the node's own (:class:`parafoil_sim.node.telemetry_messages.TickMessages`
filled from each tick), the file the recorder's writer
(:class:`parafoil_sim.recorder.mcap_file.McapRecording`) with the recorder's channels
(:func:`recording_helpers.add_typed_channel`): what ``recorder`` writes of a drop, without a
ROS graph, ticking at ``rate_hz`` of simulated time. The brake schedule's rows are commanded
at the first tick at or after their time, acting from that tick on (whose ``brake_state``
shows them; the node's holds a command from the tick before the first that shows it).
"""

from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

from rclpy.serialization import serialize_message
from recording_helpers import add_typed_channel
from std_msgs.msg import String

from parafoil_sim import topics
from parafoil_sim.flight_loop import Flight
from parafoil_sim.model.stepper import opening_step_s
from parafoil_sim.node.drop_session import Tick
from parafoil_sim.node.drop_settings import DropSettings
from parafoil_sim.node.telemetry_messages import TickMessages
from parafoil_sim.recorder.mcap_file import McapRecording

NAMESPACE = '/parafoil'
EPOCH_NS = 1_700_000_000_000_000_000


@dataclass(frozen=True)
class Truth:
    """What the recorded drop was: its inputs, the wind, the landing or last point."""

    settings: DropSettings
    final_east_m: float
    final_north_m: float
    final_time_s: float
    landed: bool


def record_drop(
    path: Path,
    settings: DropSettings,
    schedule: Sequence[tuple[float, float, float]],
    glide_s: float,
    rate_hz: float = 10.0,
    descent_model: str = 'point_mass',
) -> Truth:
    """Fly ``settings`` with ``schedule`` (rows ``(t_s, left, right)``), write it to ``path``."""
    flight = Flight(
        settings.inputs,
        settings.telemetry,
        settings.guided,
        opening_step_s=opening_step_s(settings.inputs),
        descent_model=descent_model,
    )
    messages = TickMessages('descent_recording')
    rec = McapRecording(str(path), compression='zstd', chunk_size=1 << 20, fsync=False)
    channels = [
        add_typed_channel(rec, f'{NAMESPACE}/{t.name}', t.type_name) for t in topics.TICK_TOPICS
    ]
    phase_channel = add_typed_channel(rec, f'{NAMESPACE}/phase', topics.PHASE.type_name)
    rows = sorted(schedule)
    end = flight.t_f2_s + glide_s
    phase, k, sample = None, 0, None
    while True:
        t = min(k / rate_hz, end)
        if rows and rows[0][0] <= t:
            flight.plant.advance_to(t)  # the command acts from this tick, which shows it
        while rows and rows[0][0] <= t:
            flight.plant.set_command(rows[0][1], rows[0][2])
            rows.pop(0)
        step = flight.step(t, k)
        sample = step.sample
        stamp = EPOCH_NS + round(float(sample.time_s) * 1e9)
        if step.phase != phase:
            phase = step.phase
            rec.write(phase_channel, stamp, stamp, serialize_message(String(data=str(phase))))
        tick = Tick(sample, stamp, (), False, step.truth, step.readings)
        for channel, message in zip(channels, messages.fill(tick, settings), strict=True):
            rec.write(channel, stamp, stamp, serialize_message(message))
        k += 1
        if sample.landed or t >= end:
            break
    rec.close()
    return Truth(settings, sample.east_m, sample.north_m, float(sample.time_s), sample.landed)
