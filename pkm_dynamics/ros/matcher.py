"""Stamp matcher for the three-topic input (pose, twist, accel), pure Python.

message_filters has no wheel here, so this is an ApproximateTime-like matcher with a bounded
buffer per topic: a set is emitted as soon as one message of every topic lies within
``tolerance`` (ns) of each other (equal stamps when tolerance is 0). A message that stays
unmatched for ``max_age`` (ns, measured against the newest stamp seen on any topic) is dropped, so
is the oldest message when a buffer overflows; late arrivals and reordering across the topics
within ``max_age`` are tolerated. Every dropped message is counted in ``dropped`` (per topic).

Time jumps (sim reset, looped bag, one bad stamp) never kill the input: a stamp older than the
newest by more than ``max_age`` (too late) or further ahead than ``max_ahead`` is dropped, unless
``confirm`` such stamps arrive within ``max_age`` of each other (other stamps may come in between:
the three topics are served interleaved): then time really jumped
(back: sim reset, looped bag; or forward), the matcher resets (buffers cleared, counted as
dropped) and goes on from the new time. A looped bag thus loses the first set after each loop.
Every reset and every dropped far-ahead stamp counts in ``time_jumps``. After a reset, a straggler
of the old time (a stamp within ``max_age`` below the old newest, which arrived late on its topic,
and more than ``max_age`` ahead of the new time) is dropped as unmatched: accepted, it would
move the newest stamp back to the old time and force a second reset (seen on a loaded machine,
where the topics' callbacks run out of order). ``confirm`` of them are time going back to the old
time: the matcher resets to it, as for any jump.
"""
import bisect

KINDS = ('pose', 'twist', 'accel')


class StampMatcher:
    def __init__(self, tolerance_ns=0, capacity=100, max_age_ns=500_000_000, kinds=KINDS,
                 max_ahead_ns=5_000_000_000, confirm=3):
        if tolerance_ns < 0 or max_age_ns < 0:
            raise ValueError('tolerance must be >= 0')
        if capacity < 1:
            raise ValueError('capacity must be >= 1')
        self.tolerance_ns = int(tolerance_ns)
        self.capacity = int(capacity)
        self.max_age_ns = int(max_age_ns)
        self.max_ahead_ns = int(max_ahead_ns)
        self.confirm = int(confirm)
        self._ahead = []            # consecutive far-ahead stamps (candidates of a forward jump)
        self.time_jumps = 0
        self._newest = None
        self._old_newest = None     # the newest stamp before the last reset (stragglers' time)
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
        if not self._accept_time(stamp_ns):
            self.dropped[kind] += 1
            return None
        if self._newest is None or stamp_ns > self._newest:
            self._newest = stamp_ns
            self._prune(stamp_ns - self.max_age_ns)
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

    def _accept_time(self, stamp_ns):
        """False for a stamp outside [newest - max_age, newest + max_ahead] (a straggler or a
        wrong stamp: dropped); ``confirm`` such stamps in a row, within max_age of each other,
        are a real jump (sim reset, looped bag): the matcher resets and accepts the last. A late
        message of the time before the last reset is such a candidate too, though inside the
        window: alone it is dropped (not a jump), ``confirm`` of them are time going back there."""
        newest = self._newest
        if newest is None:
            return True
        straggler = self._is_straggler(stamp_ns)
        if not straggler and newest - self.max_age_ns <= stamp_ns <= newest + self.max_ahead_ns:
            return True     # candidates stay: the topics' messages arrive interleaved
        if self._ahead and abs(stamp_ns - self._ahead[-1]) > self.max_age_ns:
            self._ahead.clear()
        self._ahead.append(stamp_ns)
        if len(self._ahead) >= self.confirm:               # a consistent new time: jump there
            self._reset()
            return True
        if stamp_ns > newest and not straggler:
            self.time_jumps += 1                           # ahead: a time jump, not a late one
        return False

    def _is_straggler(self, stamp_ns):
        """True for a late message of the time before the last reset: within ``max_age`` below the
        old newest stamp and more than ``max_age`` ahead of the new time (the new time's own
        stamps may come into that window as it goes on)."""
        old, newest = self._old_newest, self._newest
        if old is None or newest is None:
            return False
        if newest >= old - self.max_age_ns:
            self._old_newest = None                     # the new time caught up: nothing to tell apart
            return False
        return old - self.max_age_ns <= stamp_ns <= old and stamp_ns > newest + self.max_age_ns

    def _reset(self):
        self.time_jumps += 1
        self.clear()
        self._ahead.clear()
        self._old_newest = self._newest
        self._newest = None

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
