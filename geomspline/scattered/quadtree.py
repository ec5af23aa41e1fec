"""Morton codes and the adaptive, 2:1-balanced quadtree of the partition of unity."""

import numpy as np

__all__ = ["DEPTH", "MAX_NESTING", "morton", "quadtree_leaves", "cell_codes", "count_in_cells",
           "occupied_cells", "merge_counts", "sparse_count"]

DEPTH = 20  # quadtree depth limit below a top cell (2^20 cells per side)
MAX_NESTING = 4  # nested partitions of unity (each resolves another 2^20 in scale)
_MASK = (1 << DEPTH) - 1


def _part1by1(x):
    x = x.astype(np.uint64) & np.uint64(0xFFFFFFFF)
    x = (x | (x << np.uint64(16))) & np.uint64(0x0000FFFF0000FFFF)
    x = (x | (x << np.uint64(8))) & np.uint64(0x00FF00FF00FF00FF)
    x = (x | (x << np.uint64(4))) & np.uint64(0x0F0F0F0F0F0F0F0F)
    x = (x | (x << np.uint64(2))) & np.uint64(0x3333333333333333)
    x = (x | (x << np.uint64(1))) & np.uint64(0x5555555555555555)
    return x


def morton(ix, iy):
    """Morton (Z-order) key of integer coordinates below 2^32: the bits of ``ix`` and
    ``iy`` interleaved, so that nearby cells get nearby keys.

    Examples
    --------
    >>> import numpy as np
    >>> morton(np.array([0, 1, 0, 1, 2]), np.array([0, 0, 1, 1, 0])).tolist()
    [0, 1, 2, 3, 4]
    """
    return _part1by1(ix) | (_part1by1(iy) << np.uint64(1))


def _code(ix, iy, my):
    """Sortable key of global integer coordinates: top cell, then Morton order.

    Every quadtree cell is then one contiguous key interval."""
    top = ((ix >> DEPTH) * my + (iy >> DEPTH)).astype(np.uint64)
    local = _part1by1(ix & _MASK) | (_part1by1(iy & _MASK) << np.uint64(1))
    return (top << np.uint64(2 * DEPTH)) | local


_CHILD_X = np.array([0, 1, 0, 1])
_CHILD_Y = np.array([0, 0, 1, 1])


def _split(lev, ix, iy):
    h = (np.int64(1) << (DEPTH - lev)) // 2
    return (np.repeat(lev + 1, 4), (ix[:, None] + h[:, None] * _CHILD_X).ravel(),
            (iy[:, None] + h[:, None] * _CHILD_Y).ravel())


def cell_codes(icoord, my):
    """Sorted keys of integer point coordinates (the input of :func:`count_in_cells`)."""
    return np.sort(_code(icoord[:, 0], icoord[:, 1], my))


def count_in_cells(codes, start, size):
    """How many of the sorted keys ``codes`` lie in each cell [start, start + size)."""
    return np.searchsorted(codes, start + size) - np.searchsorted(codes, start)


def occupied_cells(codes, prefixes, shift):
    """Sparse counts of the sorted keys ``codes`` in cells of one size 2^shift: of the
    cells whose keys >> shift are ``prefixes`` (sorted), the indices of those holding
    keys and how many (O(len(codes) + hits log len(prefixes)))."""
    pre = codes >> np.uint64(shift)
    first = np.flatnonzero(np.r_[True, pre[1:] != pre[:-1]]) if len(pre) else np.empty(0, np.intp)
    keys, cnt = pre[first], np.diff(np.r_[first, len(pre)])
    pos = np.minimum(np.searchsorted(prefixes, keys), max(len(prefixes) - 1, 0))
    hit = (prefixes[pos] == keys) if len(prefixes) else np.zeros(len(keys), bool)
    return pos[hit], cnt[hit]


def merge_counts(*parts):
    """Sum sparse counts (indices, counts) of :func:`occupied_cells` into one."""
    idx = np.concatenate([p[0] for p in parts])
    cnt = np.concatenate([p[1] for p in parts])
    order = np.argsort(idx, kind="stable")
    idx, cnt = idx[order], cnt[order]
    first = np.flatnonzero(np.r_[True, idx[1:] != idx[:-1]]) if len(idx) else np.empty(0, np.intp)
    return idx[first], np.add.reduceat(cnt, first) if len(first) else cnt[:0]


def sparse_count(start, size, counts):
    """``count(start, size)`` of :func:`quadtree_leaves` (one level's cells) from sparse
    counts: ``counts(prefixes, shift)`` -> (indices, counts), :func:`occupied_cells` of
    every chunk of sites summed by :func:`merge_counts`."""
    order = np.argsort(start)
    shift = int(size[0]).bit_length() - 1  # size = 4^(DEPTH - level)
    idx, cnt = counts(start[order] >> np.uint64(shift), shift)
    out = np.zeros(len(start), dtype=np.int64)
    out[order[idx]] = cnt
    return out


def quadtree_leaves(icoord, mx, my, leaf_size, border_leaf_size, *, count=None):
    """Adaptive, 2:1-balanced quadtree over ``mx`` x ``my`` square top cells.

    Parameters
    ----------
    icoord : (N, 2) integer ndarray
        Point coordinates in [0, mx 2^DEPTH) x [0, my 2^DEPTH) (None with ``count``).
    mx, my : int
        Top cells along x and y.
    leaf_size : int
        A cell is split while it holds more points than this ...
    border_leaf_size : int
        ... or than this, for cells on the border of the whole box.
    count : callable, keyword-only
        ``count(start, size)`` -> points in the cells of keys [start, start + size)
        (:func:`count_in_cells` summed over chunks of points held elsewhere).

    Returns
    -------
    level, ix0, iy0 : (K,) integer ndarray
        The leaves, which tile the box; a leaf of level L has side 2^(DEPTH - L) and
        lower-left corner (ix0, iy0).

    Examples
    --------
    >>> import numpy as np
    >>> pts = np.array([[1, 1], [2, 2], [3, 3], [1 << 19, 1 << 19]])
    >>> level, ix, iy = quadtree_leaves(pts, 1, 1, leaf_size=2, border_leaf_size=2)
    >>> int(level.min()), int(((1 << (2 * DEPTH)) >> (2 * level)).sum()) == 1 << (2 * DEPTH)  # they tile the cell
    (1, True)
    """
    if count is None:
        codes = cell_codes(icoord, my)

        def count(start, size):
            return count_in_cells(codes, start, size)
    tx, ty = np.meshgrid(np.arange(mx, dtype=np.int64), np.arange(my, dtype=np.int64),
                         indexing="ij")
    lev = np.zeros(mx * my, dtype=np.int64)
    ix = tx.ravel() << DEPTH
    iy = ty.ravel() << DEPTH
    XT, YT = mx << DEPTH, my << DEPTH
    out = []
    while lev.size:
        w = np.int64(1) << (DEPTH - lev)
        start = _code(ix, iy, my)
        cnt = count(start, (w * w).astype(np.uint64))
        border = (ix == 0) | (iy == 0) | (ix + w == XT) | (iy + w == YT)
        limit = np.where(border, border_leaf_size, leaf_size)
        split = (cnt > limit) & (lev < DEPTH)
        out.append((lev[~split], ix[~split], iy[~split]))
        lev, ix, iy = _split(lev[split], ix[split], iy[split])
    lev = np.concatenate([o[0] for o in out])
    ix = np.concatenate([o[1] for o in out])
    iy = np.concatenate([o[2] for o in out])
    # 2:1 balance: no leaf may touch (edge or corner) a leaf more than twice its size
    offs = np.array([(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)])
    for _ in range(4 * DEPTH + 8):
        start = _code(ix, iy, my)
        order = np.argsort(start)
        sstart = start[order]
        w = np.int64(1) << (DEPTH - lev)
        px = ix[:, None] + w[:, None] // 2 + offs[None, :, 0] * w[:, None]
        py = iy[:, None] + w[:, None] // 2 + offs[None, :, 1] * w[:, None]
        ok = (px >= 0) & (px < XT) & (py >= 0) & (py < YT)
        src = np.broadcast_to(np.arange(lev.size)[:, None], px.shape)[ok]
        px, py = px[ok], py[ok]
        hit = order[np.searchsorted(sstart, _code(px, py, my), side="right") - 1]
        big = np.unique(hit[lev[hit] < lev[src] - 1])
        if big.size == 0:
            break
        keep = np.ones(lev.size, dtype=bool)
        keep[big] = False
        nl, nx, ny = _split(lev[big], ix[big], iy[big])
        lev = np.concatenate([lev[keep], nl])
        ix = np.concatenate([ix[keep], nx])
        iy = np.concatenate([iy[keep], ny])
    return lev, ix, iy
