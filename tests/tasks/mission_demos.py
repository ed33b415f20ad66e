"""Demonstrations for the mission tests, written as a user would record them for a scene of their own."""

from ttm.demonstration import Demonstration, Segment


def lift_drop_demos(*orders: list[str]) -> list[Demonstration]:
    """One demonstration per order: lift and drop of each object in turn, by the right hand."""
    demos = []
    for k, order in enumerate(orders):
        segs, t = [], 0.0
        for name in order:
            segs += [Segment(t, t + 1, "lift", name), Segment(t + 1, t + 2, "drop", name)]
            t += 2.5
        demos.append(Demonstration(f"d{k}", {"right": tuple(segs), "left": ()}))
    return demos
