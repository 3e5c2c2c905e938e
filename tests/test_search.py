"""Minimax and alpha-beta on trees whose values are known."""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

import pytest

from planner.search import MAX, MIN, Budget, Searcher, alphabeta, minimax


@dataclass(frozen=True)
class Node:
    """A node of an explicit tree: leaves carry a value, inner nodes a mover and children."""

    value: float | None = None
    side: int = MAX
    children: tuple[Node, ...] = ()


class TreeGame:
    """The Game protocol over explicit trees; the state is the path of child indices."""

    def __init__(self, root: Node) -> None:
        self.root = root

    def node(self, path: tuple[int, ...]) -> Node:
        n = self.root
        for i in path:
            n = n.children[i]
        return n

    def moves(self, path):
        return list(range(len(self.node(path).children)))

    def play(self, path, move):
        return (*path, move)

    def is_terminal(self, path):
        return not self.node(path).children

    def value(self, path):
        n = self.node(path)
        return n.value if n.value is not None else 0.0

    def to_move(self, path):
        return self.node(path).side

    def key(self, path):
        return path


def tree(spec, side=MAX):
    """Nested lists to Nodes with alternating movers (numbers are leaves)."""
    if isinstance(spec, int | float):
        return Node(value=float(spec))
    return Node(side=side, children=tuple(tree(c, -side) for c in spec))


def test_textbook_tree():
    game = TreeGame(tree([[3, 12, 8], [2, 4, 6], [14, 5, 2]]))
    assert minimax(game, (), 5).value == 3 and minimax(game, (), 5).move == 0
    result = alphabeta(game, (), 5)
    assert (result.value, result.move) == (3, 0)
    assert result.stats.leaves == 7  # 4 and 6 are pruned once the second MIN node shows 2
    assert result.stats.cutoffs == 1


def test_non_alternating_decisions():
    # MAX decides twice in a row (its action ended first), then MIN.
    t = Node(side=MAX, children=(
        Node(side=MAX, children=(Node(side=MIN, children=(tree(5), tree(1))), tree(2))),
        Node(side=MIN, children=(tree(4), tree(7))),
    ))
    game = TreeGame(t)
    assert minimax(game, (), 9).value == 4 and minimax(game, (), 9).move == 1
    assert alphabeta(game, (), 9).value == 4


def random_tree(rng: random.Random, depth: int) -> Node:
    if depth == 0 or rng.random() < 0.15:
        return Node(value=float(rng.randint(-5, 5)))  # few values: many ties
    side = rng.choice((MAX, MIN))
    return Node(side=side, children=tuple(random_tree(rng, depth - 1)
                                          for _ in range(rng.randint(1, 4))))


@pytest.mark.parametrize("seed", range(300))
def test_alphabeta_equals_minimax_on_random_trees(seed):
    rng = random.Random(seed)
    game = TreeGame(random_tree(rng, rng.randint(1, 6)))
    depth = rng.randint(1, 7)
    want = minimax(game, (), depth)
    shuffle = random.Random(seed + 1)

    def order(state, moves):  # any order must give the same answer
        out = list(moves)
        shuffle.shuffle(out)
        return out

    for kwargs in ({}, {"order": order}, {"use_table": True}, {"order": order, "use_table": True}):
        got = alphabeta(game, (), depth, **kwargs)
        assert (got.value, got.move) == (want.value, want.move), kwargs
        assert got.stats.leaves <= want.stats.leaves


def perfect_tree(b: int, d: int) -> Node:
    """A uniform tree where the first move is always best for whoever moves."""

    def build(level: int, acc: float, side: int) -> Node:
        if level == d:
            return Node(value=acc)
        weight = (b + 1) ** (d - level)
        sign = -1 if side == MAX else 1  # later children are worse for the mover
        return Node(side=side, children=tuple(build(level + 1, acc + sign * i * weight, -side)
                                              for i in range(b)))

    return build(0, 0.0, MAX)


@pytest.mark.parametrize(("b", "d"), [(2, 2), (2, 5), (3, 3), (3, 4), (4, 3), (5, 4)])
def test_knuth_moore_minimum_with_perfect_ordering(b, d):
    game = TreeGame(perfect_tree(b, d))
    result = alphabeta(game, (), d)
    assert result.stats.leaves == b ** math.ceil(d / 2) + b ** math.floor(d / 2) - 1
    assert minimax(game, (), d).stats.leaves == b**d
    assert result.value == minimax(game, (), d).value


def test_iterative_deepening_and_budget():
    game = TreeGame(perfect_tree(3, 6))
    searcher = Searcher(game)
    results = list(searcher.iterate((), Budget(depth=6)))
    assert [r.stats.depth for r in results] == [1, 2, 3, 4, 5, 6]
    assert results[-1].value == minimax(game, (), 6).value
    small = Searcher(game).best((), Budget(nodes=60))
    assert small.stats.depth < 6 and small.move is not None
    assert small.stats.table_hits >= 0


def test_table_saves_work_on_transpositions():
    # Both root moves reach states with the same key (and the same subtree): the second
    # is answered from the table, searched the first time with a full window.
    class Transposing(TreeGame):
        def key(self, path):
            return (len(path), path[1:])

    same = [[1, 2], [3, 4]]
    game = Transposing(tree([same, same]))
    with_table = alphabeta(game, (), 3, use_table=True)
    without = alphabeta(game, (), 3)
    assert with_table.value == without.value == minimax(game, (), 3).value
    assert with_table.stats.table_hits > 0 and with_table.stats.nodes < without.stats.nodes
