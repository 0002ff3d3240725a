"""Sliding-window kernels in linear time: max (or log-sum-exp) and until over index ranges.

Every temporal operator reduces its operand over one index range per sample,
``[lo_k, hi_k)``, with both bounds non-decreasing in k (see
:func:`planners.stl.signals.window_bounds`). Each kernel splits every range
into disjoint pieces read from a constant number of block scans, in the manner
of van Herk and Gil-Werman: with blocks of size ``B`` no longer than the
shortest range, a range is the suffix of its first block, whole blocks in
between, and the prefix of its last block. The whole blocks are the same
problem on the block totals (an array ``B`` times shorter), so the work is
linear in the signal for any window on a uniform grid, and grows only with
the log of the spread of window lengths on an uneven one.

The pieces are disjoint, so any associative operation works, not only
idempotent ones: ``max``, ``logaddexp`` (the smooth max, exactly, not a bound)
and the until monoid ``(u1, m1) . (u2, m2) = (max(u1, min(m1, u2)), min(m1, m2))``
of Donze, Ferrere and Maler, where ``u`` is the until over a range and ``m``
the min of its left operand there.
"""

from __future__ import annotations

import math

import numpy as np

_NEG = -np.inf
_POS = np.inf

#: Largest block the until kernel scans right to left one offset at a time.
_UNTIL_BLOCK = 1024

#: Longest signal whose unbounded until is one doubling scan rather than blocks.
_SCAN_LIMIT = 1 << 16


def window_reduce(values: np.ndarray, lo: np.ndarray, hi: np.ndarray, join: np.ufunc) -> np.ndarray:
    """``join``-reduce of ``values[lo_k:hi_k]`` for every k (``-inf`` where the range is empty).

    ``join`` is ``np.maximum`` or ``np.logaddexp`` (on lifted values); both
    treat ``-inf`` as neutral. Ranges ending at ``len(values)`` read one
    suffix scan, so unbounded windows cost a single pass. Every case is a
    full-length gather and an ``np.where`` (no boolean indexing): the cost is a
    handful of passes over the signal.
    """
    v = np.asarray(values, dtype=float)
    lo = np.asarray(lo, dtype=np.intp)
    hi = np.asarray(hi, dtype=np.intp)
    n = len(v)
    size = hi - lo
    if n == 0 or len(lo) == 0:
        return np.full(len(lo), _NEG)
    first = np.minimum(lo, n - 1)  # a valid index even for empty ranges
    tail = hi >= n
    out = join.accumulate(v[::-1])[::-1][first]  # right for every range that reaches the end
    inner = ~tail & (size > 1)
    if inner.any():
        blocked = _blocked(v, lo, hi, join, int(size[inner].min()))
        out = np.where(inner, blocked, out)
    out = np.where(~tail & (size == 1), v[first], out)
    return np.where(size > 0, out, _NEG)


def _blocked(v: np.ndarray, lo: np.ndarray, hi: np.ndarray, join: np.ufunc, b: int) -> np.ndarray:
    """Ranges with blocks of size b (>= 2) no longer than the range (others: garbage)."""
    b = max(2, b)
    n = len(v)
    nb = -(-n // b)
    padded = np.full(nb * b, _NEG)
    padded[:n] = v
    blocks = padded.reshape(nb, b)
    prefix = join.accumulate(blocks, axis=1).ravel()
    suffix = join.accumulate(blocks[:, ::-1], axis=1)[:, ::-1].ravel()
    lo_c = np.minimum(lo, n - 1)
    end = np.clip(hi - 1, 0, n - 1)
    first, last = lo_c // b, end // b
    out = suffix[lo_c]  # [lo, end of its block): the whole range when it is one block
    out = join(out, np.where(first < last, prefix[end], _NEG))
    gap = last - first
    totals = suffix[::b]
    out = join(out, np.where(gap == 2, totals[np.minimum(first + 1, nb - 1)], _NEG))
    wide = gap > 2
    if wide.any():
        inner = window_reduce(totals, first[wide] + 1, last[wide], join)
        out[wide] = join(out[wide], inner)
    return out


def window_max(values: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Max of ``values`` over each range (``-inf`` where empty)."""
    return window_reduce(values, lo, hi, np.maximum)


def window_min(values: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Min of ``values`` over each range (``+inf`` where empty)."""
    return -window_reduce(-np.asarray(values, dtype=float), lo, hi, np.maximum)


# --- until ------------------------------------------------------------------------


def until(
    phi: np.ndarray, psi: np.ndarray, ks: np.ndarray, lo: np.ndarray, hi: np.ndarray
) -> np.ndarray:
    """``max_{j in [lo_k, hi_k)} min(psi[j], min(phi[k..j-1]))`` for every k (``ks <= lo``).

    The part of phi before the window, ``[k, lo_k)``, is a plain window min;
    the rest is the until monoid reduced over ``[lo_k, hi_k)``. ``-inf`` where
    the window is empty.
    """
    phi = np.asarray(phi, dtype=float)
    psi = np.asarray(psi, dtype=float)
    ks = np.asarray(ks, dtype=np.intp)
    u = _until_ranges(phi, psi, np.asarray(lo), np.asarray(hi))[0]
    if np.array_equal(ks, lo):  # windows starting at 0: nothing of phi before them
        return u
    return np.minimum(window_min(phi, ks, lo), u)


def _combine(
    u1: np.ndarray, m1: np.ndarray, u2: np.ndarray, m2: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The until monoid: range 1 followed by range 2."""
    return np.maximum(u1, np.minimum(m1, u2)), np.minimum(m1, m2)


def _until_ranges(
    phi: np.ndarray, psi: np.ndarray, lo: np.ndarray, hi: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """``(u, m)`` of the until monoid over ``[lo_k, hi_k)``: u ``-inf``, m ``+inf`` if empty."""
    lo = lo.astype(np.intp)
    hi = hi.astype(np.intp)
    n = len(phi)
    u = np.full(len(lo), _NEG)
    m = np.full(len(lo), _POS)
    size = hi - lo
    live = size > 0
    if n == 0 or not live.any():
        return u, m
    tail = live & (hi >= n)
    if tail.any():  # ranges to the end: one suffix scan serves them all
        su, sm = _suffix_products(phi, psi)
        u[tail], m[tail] = su[lo[tail]], sm[lo[tail]]
    one = live & ~tail & (size == 1)
    u[one], m[one] = psi[lo[one]], phi[lo[one]]
    rest = live & ~tail & (size > 1)
    if not rest.any():
        return u, m
    b = int(min(_UNTIL_BLOCK, max(2, size[rest].min())))
    bpsi, bphi = _blocks(psi, phi, b)
    s_u, s_m = _block_suffix(bpsi, bphi)
    p_u, p_m = _block_prefix(bpsi, bphi)
    r_lo, r_hi = lo[rest], hi[rest]
    first, last = r_lo // b, (r_hi - 1) // b
    ru, rm = s_u[r_lo], s_m[r_lo]  # [lo, end of its block)
    # a range inside one block is a suffix of it here only when it reaches the block's end
    inside = first == last
    ends_early = inside & (r_hi < np.minimum((first + 1) * b, n))
    if ends_early.any():  # short ranges (shorter than b only near uneven gaps): direct
        eu, em = _until_direct(phi, psi, r_lo[ends_early], r_hi[ends_early])
        ru[ends_early], rm[ends_early] = eu, em
    middle = ~inside & (last - first >= 2)
    if middle.any():
        tu, tm = s_u[::b], s_m[::b]
        mu, mm = _until_ranges(tm, tu, first[middle] + 1, last[middle])
        ru[middle], rm[middle] = _combine(ru[middle], rm[middle], mu, mm)
    two = ~inside
    ru[two], rm[two] = _combine(ru[two], rm[two], p_u[r_hi[two] - 1], p_m[r_hi[two] - 1])
    u[rest], m[rest] = ru, rm
    return u, m


def _suffix_products(phi: np.ndarray, psi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The until monoid over ``[j, n)`` for every j (the unbounded until from j).

    Short signals: a doubling scan over clamp functions (``u_j = max(psi_j,
    min(phi_j, u_{j+1}))`` is the clamp of ``u_{j+1}`` into ``[psi_j,
    max(psi_j, phi_j)]``, and clamps compose into clamps), log2(n) numpy steps.
    Long ones: suffixes within blocks, then the same on the block totals.
    """
    n = len(phi)
    m = np.minimum.accumulate(phi[::-1])[::-1]
    if n <= _SCAN_LIMIT:
        low, high = psi.copy(), np.maximum(psi, phi)
        step = 1
        while step < n:  # C_j <- C_j o C_{j+step}
            l2, h2, l1, h1 = low[step:], high[step:], low[:-step], high[:-step]
            low = np.concatenate([np.minimum(np.maximum(l2, l1), h1), low[n - step :]])
            high = np.concatenate([np.minimum(np.maximum(h2, l1), h1), high[n - step :]])
            step *= 2
        return low, m  # clip(-inf, low, high) = low
    b = min(_UNTIL_BLOCK, max(64, int(math.sqrt(n))))
    bpsi, bphi = _blocks(psi, phi, b)
    nb = bpsi.shape[0]
    s_u, s_m = _block_suffix(bpsi, bphi)
    t_u, t_m = _suffix_products(s_m[::b], s_u[::b])  # over the blocks after each block
    after_u = np.append(t_u[1:], _NEG)[np.arange(nb * b) // b]
    after_m = np.append(t_m[1:], _POS)[np.arange(nb * b) // b]
    u, _ = _combine(s_u, s_m, after_u, after_m)
    return u[:n], m


def _blocks(psi: np.ndarray, phi: np.ndarray, b: int) -> tuple[np.ndarray, np.ndarray]:
    """Both signals in rows of ``b`` samples, the last row padded with the until's neutral
    values (psi never holds, phi always does), so padding changes no result."""
    n = len(psi)
    nb = -(-n // b)
    ppsi = np.full(nb * b, _NEG)
    ppsi[:n] = psi
    pphi = np.full(nb * b, _POS)
    pphi[:n] = phi
    return ppsi.reshape(nb, b), pphi.reshape(nb, b)


def _block_prefix(psi: np.ndarray, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Until monoid over [block start, j] for every j: two accumulations along the blocks."""
    m = np.minimum.accumulate(phi, axis=1)
    before = np.empty_like(m)
    before[:, 0] = _POS
    before[:, 1:] = m[:, :-1]
    u = np.maximum.accumulate(np.minimum(psi, before), axis=1)
    return u.ravel(), m.ravel()


def _block_suffix(psi: np.ndarray, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Until monoid over [j, block end) for every j: right to left, all blocks at once."""
    nb, b = psi.shape
    m = np.minimum.accumulate(phi[:, ::-1], axis=1)[:, ::-1]
    u = np.empty_like(psi)
    acc = np.full(nb, _NEG)
    for d in range(b - 1, -1, -1):  # u_j = max(psi_j, min(phi_j, u_{j+1}))
        acc = np.maximum(psi[:, d], np.minimum(phi[:, d], acc))
        u[:, d] = acc
    return u.ravel(), m.ravel()


def _until_direct(
    phi: np.ndarray, psi: np.ndarray, lo: np.ndarray, hi: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The monoid over short ranges, one offset at a time (ranges shorter than a block)."""
    u = np.full(len(lo), _NEG)
    m = np.full(len(lo), _POS)
    for d in range(int((hi - lo).max(initial=0))):
        j = lo + d
        ok = j < hi
        jj = np.where(ok, j, 0)
        u = np.where(ok, np.maximum(u, np.minimum(m, psi[jj])), u)
        m = np.where(ok, np.minimum(m, phi[jj]), m)
    return u, m


__all__ = ["until", "window_max", "window_min", "window_reduce"]
