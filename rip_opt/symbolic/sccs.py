"""Strongly connected components of a graph given as successor lists (iterative Tarjan)."""

from __future__ import annotations

from collections.abc import Sequence


def strongly_connected_components(successors: Sequence[Sequence[int]]) -> list[int]:
    """Component id of every node ``0..n-1``; ids are in reverse topological order of the components.

    Two nodes share an id iff each reaches the other.  Runs in ``O(nodes + edges)`` without recursion.
    """
    n = len(successors)
    index = [-1] * n
    low = [0] * n
    on_stack = [False] * n
    component = [-1] * n
    stack: list[int] = []
    counter = 0
    n_components = 0
    for root in range(n):
        if index[root] != -1:
            continue
        work = [(root, 0)]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack[root] = True
        while work:
            node, child = work[-1]
            succ = successors[node]
            if child < len(succ):
                work[-1] = (node, child + 1)
                nxt = succ[child]
                if index[nxt] == -1:
                    index[nxt] = low[nxt] = counter
                    counter += 1
                    stack.append(nxt)
                    on_stack[nxt] = True
                    work.append((nxt, 0))
                elif on_stack[nxt]:
                    low[node] = min(low[node], index[nxt])
                continue
            work.pop()
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[node])
            if low[node] == index[node]:
                while True:
                    member = stack.pop()
                    on_stack[member] = False
                    component[member] = n_components
                    if member == node:
                        break
                n_components += 1
    return component


def nontrivial_components(successors: Sequence[Sequence[int]], component: Sequence[int]) -> set[int]:
    """Ids of components that hold a cycle (more than one node, or a node with a self-loop)."""
    sizes: dict[int, int] = {}
    for c in component:
        sizes[c] = sizes.get(c, 0) + 1
    result = {c for c, size in sizes.items() if size > 1}
    for node, succ in enumerate(successors):
        if node in succ:
            result.add(component[node])
    return result
