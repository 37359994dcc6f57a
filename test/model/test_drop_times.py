"""stepper.drop_times: the one rule of a drop's end offline, on a plant that only keeps time."""

import math

from parafoil_sim.model.stepper import drop_times


class Clock:
    """A plant whose t_f2 is infinite until ``t_r1_s`` (a reefed drop) and lands at ``ground``."""

    def __init__(self, t_f2_s, t_r1_s=None, ground_s=math.inf):
        self._t_f2_s, self.t_r1_s, self.ground_s = t_f2_s, t_r1_s, ground_s
        self.time_s = 0.0

    @property
    def t_f2_s(self):
        reefed = self.t_r1_s is not None and self.time_s < self.t_r1_s
        return math.inf if reefed else self._t_f2_s

    @property
    def landed(self):
        return self.time_s >= self.ground_s

    def fly(self, times):
        flown = []
        for t, on_grid in times:
            self.time_s = t
            flown.append((t, on_grid))
        return flown


def test_the_grid_the_stops_the_kinks_and_the_end():
    plant = Clock(t_f2_s=1.0)
    flown = plant.fly(drop_times(plant, 0.5, 0.5, stops=(0.25, 0.5, 9.0), kinks=lambda: (0.7,)))
    assert flown == [(0.0, True), (0.25, False), (0.5, True), (0.7, False), (1.0, True),
                     (1.5, True)]  # fmt: skip


def test_a_reefed_drops_end_is_set_where_its_t_f2_becomes_known():
    plant = Clock(t_f2_s=2.0, t_r1_s=1.5)
    flown = plant.fly(drop_times(plant, 0.3, 1.0, kinks=lambda: (1.5,)))
    assert [t for t, _ in flown] == [0.0, 1.0, 1.5, 2.0, 2.3]
    # without the kink the tick past t_r1 is flown, and the end follows it
    plant = Clock(t_f2_s=2.0, t_r1_s=1.5)
    assert [t for t, _ in plant.fly(drop_times(plant, 0.3, 1.0))] == [0.0, 1.0, 2.0, 2.3]


def test_the_times_end_at_touchdown_and_past_an_end_set_late():
    plant = Clock(t_f2_s=1.0, ground_s=0.6)
    assert [t for t, _ in plant.fly(drop_times(plant, 10.0, 0.2))] == [
        0.0,
        0.2,
        0.4,
        0.6000000000000001,
    ]
    plant = Clock(t_f2_s=1.0, t_r1_s=0.5)  # the tick at 2.0 passes disreef and the end, 1.1
    assert [t for t, _ in plant.fly(drop_times(plant, 0.1, 2.0))] == [0.0, 2.0]
