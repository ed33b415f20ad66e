"""The network that steps 2 and 3 fix relations in: a relation is fixed only if it stays path consistent."""

from __future__ import annotations

from types import MappingProxyType

from ttm.allen import Relation
from ttm.consistency import ALL, path_consistent
from ttm.trace import Network, Pair


class NetworkFixer:
    """Steps 2 and 3's working copy of a :class:`Network`: fix a relation if it stays path consistent."""

    def __init__(self, n: int):
        self.fixed: dict[Pair, Relation] = {}
        self.group = list(range(n))
        self.members: dict[int, set[int]] = {k: {k} for k in range(n)}
        self.networks: dict[int, dict[Pair, int]] = {k: {} for k in range(n)}

    @classmethod
    def thaw(cls, network: Network) -> "NetworkFixer":
        fixer = cls(0)
        fixer.fixed = dict(network.fixed)
        fixer.group = list(network.component)
        fixer.members = {}
        for i, k in enumerate(fixer.group):
            fixer.members.setdefault(k, set()).add(i)
        fixer.networks = {k: dict(c) for k, c in network.constraints.items()}
        return fixer

    def freeze(self) -> Network:
        return Network(
            MappingProxyType(dict(self.fixed)), tuple(self.group),
            MappingProxyType({k: MappingProxyType(dict(c)) for k, c in self.networks.items()}),
        )

    def fix(self, i: int, j: int, r: Relation) -> bool:
        """Fix ``i r j`` if the fixed network of the two components stays path consistent.

        The networks kept are path consistent already, so only what follows from the new pair needs
        propagating (incremental PC-2).
        """
        a, b = self.group[i], self.group[j]
        network = self.networks[a] if a == b else {**self.networks[a], **self.networks[b]}
        allowed = network.get((i, j), ALL) & 1 << r.index
        if not allowed:
            return False  # already ruled out by what was fixed before
        tightened = path_consistent(self.members[a] | self.members[b], {**network, (i, j): allowed}, changed=[(i, j)])
        if tightened is None:
            return False
        if a != b:
            keep, gone = (a, b) if len(self.members[a]) >= len(self.members[b]) else (b, a)
            for k in self.members[gone]:
                self.group[k] = keep
            self.members[keep] |= self.members.pop(gone)
            del self.networks[gone]
            a = keep
        self.networks[a] = tightened
        self.fixed[min(i, j), max(i, j)] = r if i < j else r.inverse
        return True
