"""Stamp matcher for the three-topic input (pose, twist, accel), pure Python.

message_filters has no wheel here, so this is an ApproximateTime-like matcher with a bounded
buffer per topic: a set is emitted as soon as one message of every topic lies within
``tolerance`` (ns) of each other (equal stamps when tolerance is 0). A message that stays
unmatched for ``max_age`` (ns, measured against the newest stamp seen on any topic) is dropped, so
is the oldest message when a buffer overflows; late arrivals and reordering across the topics
within ``max_age`` are tolerated. Every dropped message is counted in ``dropped`` (per topic).
"""
import bisect

KINDS = ('pose', 'twist', 'accel')


class StampMatcher:
    def __init__(self, tolerance_ns=0, capacity=100, max_age_ns=500_000_000, kinds=KINDS):
        if tolerance_ns < 0 or max_age_ns < 0:
            raise ValueError('tolerance must be >= 0')
        if capacity < 1:
            raise ValueError('capacity must be >= 1')
        self.tolerance_ns = int(tolerance_ns)
        self.capacity = int(capacity)
        self.max_age_ns = int(max_age_ns)
        self._newest = None
        self.kinds = tuple(kinds)
        self._stamps = {k: [] for k in self.kinds}   # sorted stamps per kind
        self._msgs = {k: [] for k in self.kinds}     # messages in the same order
        self.dropped = {k: 0 for k in self.kinds}
        self.matched = 0

    @property
    def dropped_total(self):
        return sum(self.dropped.values())

    def pending(self, kind):
        return len(self._stamps[kind])

    def _drop_index(self, kind, i):
        del self._stamps[kind][i]
        del self._msgs[kind][i]
        self.dropped[kind] += 1

    def _closest(self, kind, stamp):
        """Index of the buffered message of ``kind`` closest to ``stamp`` within tolerance."""
        stamps = self._stamps[kind]
        i = bisect.bisect_left(stamps, stamp)
        best, best_d = None, None
        for j in (i - 1, i):
            if 0 <= j < len(stamps):
                d = abs(stamps[j] - stamp)
                if d <= self.tolerance_ns and (best_d is None or d < best_d):
                    best, best_d = j, d
        return best

    def add(self, kind, stamp_ns, msg):
        """Buffer one message; return a dict kind -> (stamp_ns, msg) when a set is complete."""
        if self._newest is None or stamp_ns > self._newest:
            self._newest = stamp_ns
            self._prune(stamp_ns - self.max_age_ns)
        elif stamp_ns < self._newest - self.max_age_ns:
            self.dropped[kind] += 1     # too late to ever be matched
            return None
        stamps, msgs = self._stamps[kind], self._msgs[kind]
        i = bisect.bisect_right(stamps, stamp_ns)
        stamps.insert(i, stamp_ns)
        msgs.insert(i, msg)
        if len(stamps) > self.capacity:
            self._drop_index(kind, 0)
            if i == 0:          # the new message itself was the oldest and is gone
                return None
            i -= 1
        idx = {kind: i}
        for other in self.kinds:
            if other == kind:
                continue
            j = self._closest(other, stamp_ns)
            if j is None:
                return None
            idx[other] = j
        chosen = {k: self._stamps[k][j] for k, j in idx.items()}
        if max(chosen.values()) - min(chosen.values()) > self.tolerance_ns:
            return None
        out = {}
        for k, j in idx.items():
            out[k] = (self._stamps[k].pop(j), self._msgs[k].pop(j))
        self.matched += 1
        return out

    def _prune(self, horizon):
        for k in self.kinds:
            stamps = self._stamps[k]
            while stamps and stamps[0] < horizon:
                self._drop_index(k, 0)

    def clear(self):
        """Forget everything buffered (counted as dropped)."""
        for k in self.kinds:
            self.dropped[k] += len(self._stamps[k])
            self._stamps[k].clear()
            self._msgs[k].clear()
