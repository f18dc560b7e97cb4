"""conftest.lane_order: which tests start each xdist worker's queue."""

from __future__ import annotations

from conftest import lane_order


class Item:
    def __init__(self, name: str, *markers: str):
        self.name, self.markers = name, set(markers)

    def get_closest_marker(self, name: str):
        return name if name in self.markers else None

    def __repr__(self) -> str:
        return self.name


def names(items) -> list[str]:
    return [i.name for i in items]


ITEMS = [Item("a"), Item("S1", "slow"), Item("b"), Item("F1", "slow", "franka"), Item("c"),
         Item("S2", "slow"), Item("F2", "franka"), Item("d"), Item("S3", "slow"), Item("e"),
         Item("f")]


def test_two_workers_share_every_slow_test_the_franka_ones_too():
    # slow in turn: S1 S2 to worker 0, F1 S3 to worker 1; then the others in two parts
    order = names(lane_order(ITEMS, 2))
    others = ["a", "b", "c", "F2", "d", "e", "f"]  # F2 is not slow: one of the others
    assert order == ["S1", "S2", *others[:3], "F1", "S3", *others[3:]]


def test_with_a_third_worker_the_franka_tests_start_the_last_queue():
    order = names(lane_order(ITEMS, 3))
    # the 6 tests neither slow nor franka split in three; the slow ones alternate over the
    # first two workers; every franka test (slow or not) opens the third
    assert order == ["S1", "S3", "a", "b", "S2", "c", "d", "F1", "F2", "e", "f"]
    assert sorted(order) == sorted(names(ITEMS))
