"""The 3D canvas restacks only the items whose place changed (canvas3d.restack_moves);
applying the moves to the old stacking gives the new one."""

from __future__ import annotations

import random

from quadruped_gui.canvas3d import restack_moves


def apply(stack: list[int], moves) -> list[int]:
    s = list(stack)
    for item, below in moves:
        if item in s:
            s.remove(item)
        s.insert(0 if below is None else s.index(below) + 1, item)
    return s


def test_an_unchanged_order_moves_nothing():
    assert restack_moves([1, 2, 3, 4], [1, 2, 3, 4]) == []
    assert restack_moves([], []) == []


def test_one_swap_moves_one_item():
    assert len(restack_moves([1, 2, 3, 4, 5], [1, 2, 4, 3, 5])) == 1
    assert restack_moves([1, 2, 3], [2, 1, 3]) in ([(1, 2)], [(2, None)])


def test_random_orders_come_out_right_with_few_moves():
    rng = random.Random(7)
    for _ in range(300):
        old = rng.sample(range(40), rng.randint(0, 30))
        kept = [i for i in old if rng.random() < 0.8]
        new = kept + rng.sample(range(40, 60), rng.randint(0, 5))  # new items, created on top
        rng.shuffle(new) if rng.random() < 0.3 else None
        if rng.random() < 0.5 and len(new) > 2:  # a nearly kept order: two neighbours swap
            new = sorted(new, key=lambda i: old.index(i) if i in old else 100 + i)
            j = rng.randrange(len(new) - 1)
            new[j], new[j + 1] = new[j + 1], new[j]
        stack = old + [i for i in new if i not in old]  # created items start on top
        moves = restack_moves(old, new)
        got = [i for i in apply(stack, moves) if i in new]
        assert got == new
        assert len(moves) <= len(new)
