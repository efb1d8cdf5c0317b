"""The node processes' heap (glibc malloc): a fixed mmap threshold, and what the heap holds.

Why a fixed threshold: glibc serves a block of at least M_MMAP_THRESHOLD bytes (128 KiB at
start) with mmap, and gives it back to the OS when it is freed; but the first time such a block
is freed, glibc raises the threshold to that block's size (up to 32 MiB), and from then on blocks
of that size come from the heap of the thread's malloc arena. A recording node builds a chunk of
about 0.6 MB a second (and its compressed copy) on the recorder's writer thread: with a raised
threshold those buffers are carved out of that arena, and the free space they leave grows in
pieces that do not go back to the OS. Measured in bench/soak.py's recording phase (6UPS, 1 kHz,
RSS between 65 s and 185 s): +28 MB/h with glibc's rule, the free heap fluctuating up to 9.5 MB;
+3.7 MB/h with the threshold fixed, the free heap flat at 5.9 MB. Setting the threshold once
(mallopt(M_MMAP_THRESHOLD)) turns the raising off: every large buffer is mapped and unmapped
again, at a page fault per 4 KiB of it (about 150 per recorded second).

Nothing here on other C libraries (musl, macOS): :func:`fix_mmap_threshold` returns False there.
"""
import ctypes

M_MMAP_THRESHOLD = -3                 # glibc's mallopt parameter number (malloc.h)
MMAP_THRESHOLD_BYTES = 128 * 1024     # glibc's own initial threshold, kept fixed


class _Mallinfo2(ctypes.Structure):
    _fields_ = [(name, ctypes.c_size_t) for name in (
        'arena', 'ordblks', 'smblks', 'hblks', 'hblkhd', 'usmblks', 'fsmblks', 'uordblks',
        'fordblks', 'keepcost')]


def _libc(symbol):
    try:
        return getattr(ctypes.CDLL(None), symbol)
    except (OSError, AttributeError):
        return None


def fix_mmap_threshold(threshold=MMAP_THRESHOLD_BYTES):
    """Fix glibc's mmap threshold at ``threshold`` bytes for this process (see the module
    docstring); False where there is no glibc mallopt or it refuses."""
    mallopt = _libc('mallopt')
    if mallopt is None:
        return False
    mallopt.argtypes, mallopt.restype = (ctypes.c_int, ctypes.c_int), ctypes.c_int
    return bool(mallopt(M_MMAP_THRESHOLD, int(threshold)))


def heap_kib():
    """{'in_use', 'mapped', 'free'} KiB of this process's malloc heap (glibc mallinfo2): blocks
    allocated (arenas and mapped), of them mapped, and free space kept inside the arenas; None
    without glibc. In use growing is a leak (native or a Python object too large for Python's
    own allocator); free growing while in use stays flat is fragmentation."""
    mallinfo2 = _libc('mallinfo2')
    if mallinfo2 is None:
        return None
    mallinfo2.restype = _Mallinfo2
    m = mallinfo2()
    return {'in_use': (m.uordblks + m.hblkhd) // 1024, 'mapped': m.hblkhd // 1024,
            'free': m.fordblks // 1024}
