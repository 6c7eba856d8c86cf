"""Fault indicators in the squared envelope spectrum, with thresholds from no-fault statistics.

A localized defect puts lines in the squared envelope spectrum (SES) at exact harmonics
h * f' of one fundamental f' (plus, for the inner race, sidebands h * f' +- f_shaft), where f'
lies within the slip tolerance of the kinematic frequency f_d: |f' - f_d| <= slip * f_d.
The indicator scans f' over that range on a grid of step 1 / (T * H) (so the highest
harmonic H moves by one bin per step) and, for each candidate comb, tests every line.

Under the no-fault hypothesis H0 (stationary Gaussian band-passed noise) the SES power of
one bin is exponential about a slowly varying floor. For a line:

- X is the larger of the two bins around h * f' + s * f_shaft;
- the floor M is the median of the n = 2R + 1 bins around the nominal line, with
  R = max(20, 4 * the widest tolerance slip * h * f_d + 1 / T of the lines tested); the few
  bins of a line itself hardly move a median and can only raise it (conservative);
- with M the k-th order statistic (k = ceil(n/2)) of n exponentials, Renyi's representation
  gives the exact tail of one bin, P(X > s M) = prod_{i=1..k} (n-i+1) / (n-i+1+s) (summed
  in logs by the midpoint rule, error < 1e-3 in ln P), and the larger of two bins has
  p = 1 - (1 - P)^2.

The p-values of the lines of one comb are combined by Fisher's method: T = -2 sum ln p_j is
chi-square with 2J degrees of freedom under H0, giving the comb's p-value. Modulation at
the shaft rate makes sideband *pairs*, so the two sidebands h f' +- f_shaft count as one
test through their weaker member, p_pair = max(p-, p+)^2 (exact under H0 for independent
uniform p-values): an isolated line of another origin (a belt, a motor) that happens to fall
on one sideband does not count as modulation. The score is
-log10 of the smallest comb p-value over the C candidate combs; the alarm threshold is
log10(n_tests * C / alpha), Bonferroni-corrected for the combs scanned and for the n_tests
(defect, band) pairs tried in the decision, so a noise window raises an alarm with
probability at most alpha. ``margin`` = score / threshold.

Everything is vectorised over the B candidate bands, the C candidate combs and the J lines
of all families at once (arrays (B, C, J)), so trying many bands and combs costs a few
array operations, not a loop. What does not depend on the spectrum is cached: the index
tables of the lines (per families' harmonics and sidebands) and the layout of the combs in
SES bins, their floor neighbourhoods and shaft-harmonic and competitor tests (per families,
shaft rate, bin step, slip and SES length, so consecutive windows at one speed share it).

A line that something else explains is no evidence of a defect: a line within two bins of a
shaft harmonic k * f_shaft (unbalance, misalignment and looseness modulate at those), or of a
line (harmonic +- shaft rate) of the best comb of the competing race (e.g. 3 BPFO ~ 2 BPFI
for a 6205 bearing), is reported with ``shared=True`` and left out of the score.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.special import gammaincc

from backend.detection.envelope import EnvelopeSpectra

FLOOR_BLOCK = 201  # SES bins per floor block (n of the median's order statistic)
SHARED_BINS = 2.0
MAX_WIDTH = 6
COMB_STEP_BINS = 2.0  # bins the highest line moves from one candidate comb to the next
WIDTH_GROWTH = 2
LOG_FACTORIAL = np.array([math.lgamma(i + 1.0) for i in range(256)])
SIDEBAND_SHIFTS = np.array([-1.0, 0.0, 1.0])


@dataclass(slots=True)  # not frozen: a frozen dataclass takes 4x as long to build
class HarmonicPeak:
    """One tested line of the best comb.

    ``expected_hz`` is the kinematic line h * f_d + sideband * f_shaft; ``frequency_hz`` the
    SES bin found; ``peak_to_floor`` that bin's power over the local median floor (a ratio);
    ``p_value`` the probability under H0 of so high a bin at that place; ``shared`` marks a
    line explained by a shaft harmonic or by the competing race, left out of the score.
    """

    harmonic: int
    sideband: int
    expected_hz: float
    frequency_hz: float
    peak_to_floor: float
    p_value: float
    shared: bool = False


@dataclass(slots=True)
class Indicator:
    """Evidence for one defect frequency in the squared envelope spectrum.

    ``score`` is -log10 of the (uncorrected) Fisher p-value of the best comb's non-shared
    ``peaks``, ``series_score`` the same without its strongest line (a race fault makes a
    harmonic series, or a fundamental with sidebands, not one line); ``threshold`` and
    ``warning_threshold`` are log10(corrections / probability) for ``score`` (corrected
    for every comb scanned), ``series_threshold`` and ``series_warning_threshold`` the same
    for ``series_score`` (corrected for the combs one line can enter). ``margin`` =
    min(score / threshold, series_score / series_threshold) (a ratio: above 1 means both
    are exceeded, ``exceeded``); ``p_value`` is the corrected probability that noise, or
    noise with one line of another origin, scores as high (the larger of the two corrected
    p-values); ``effect_size`` the SES amplitude of the comb's counted lines relative to
    the SES RMS around them, sqrt(ln 2 * peak / median floor), averaged (about 1 for
    noise); ``fundamental_hz`` is the f' of the best comb.
    """

    name: str
    frequency_hz: float
    fundamental_hz: float
    score: float
    threshold: float
    warning_threshold: float
    margin: float
    exceeded: bool
    p_value: float
    peaks: tuple[HarmonicPeak, ...]
    series_score: float = 0.0
    series_threshold: float = math.inf
    series_warning_threshold: float = math.inf
    warning_margin: float = 0.0
    effect_size: float = 0.0


@dataclass(frozen=True)
class LineFamily:
    """The lines tested for one defect: harmonics h of ``fault_hz`` with shaft sidebands."""

    name: str
    fault_hz: float
    harmonics: tuple[int, ...]
    sidebands: tuple[int, ...]

    def lines(self) -> list[tuple[int, int]]:
        """(harmonic, sideband) pairs."""
        return [(h, s) for h in self.harmonics for s in self.sidebands]


@dataclass(frozen=True, eq=False)
class LineTable:
    """Index arrays of the J lines of some families, family after family (read-only).

    ``family[j]``, ``harmonic[j]`` and ``sideband[j]`` describe line j; ``partner[j]`` is the
    column of the mirror sideband (h, -s) (j itself for s = 0); ``fisher_weights`` (J, F) is
    -2 where line j belongs to family f (0 elsewhere), so ``ln_p @ fisher_weights`` is each
    family's Fisher sum -2 sum ln p; ``counts`` is 1 where line j belongs to family f, 1/2 for
    a member of a sideband pair (a pair counts as one line), so ``x @ counts`` counts lines;
    ``term_weights`` (J) is 1 for a line, 2 for a pair member (a pair's Fisher term is
    -2 ln max(p-, p+)^2, twice its members' -2 ln max(p-, p+)); ``starts`` (F) the first
    column of each family; ``pair_family`` (F) marks the families with sidebands,
    ``pair_weights`` and ``pair_counts`` (J, F) are ``fisher_weights`` and ``counts`` on
    their sideband pairs alone.
    """

    lines: tuple[tuple[str, int, int], ...]
    family: np.ndarray
    harmonic: np.ndarray
    sideband: np.ndarray
    partner: np.ndarray
    fisher_weights: np.ndarray
    counts: np.ndarray
    term_weights: np.ndarray
    starts: np.ndarray
    pair_family: np.ndarray
    pair_weights: np.ndarray
    pair_counts: np.ndarray


def _read_only(*arrays: np.ndarray) -> None:
    for a in arrays:
        a.flags.writeable = False


@functools.lru_cache(maxsize=16)
def line_table(layout: tuple[tuple[str, tuple[int, ...], tuple[int, ...]], ...]) -> LineTable:
    """The ``LineTable`` of families given as (name, harmonics, sidebands), cached."""
    lines = tuple((name, h, s) for name, hs, ss in layout for h in hs for s in ss)
    sizes = [len(hs) * len(ss) for _, hs, ss in layout]
    index = {line: j for j, line in enumerate(lines)}
    partner = np.array([index.get((name, h, -s), j) for j, (name, h, s) in enumerate(lines)])
    family = np.repeat(np.arange(len(layout)), sizes)
    member = (family[:, None] == np.arange(len(layout))).astype(float)
    weight = np.where(partner == np.arange(len(lines)), 1.0, 0.5)
    pair = (partner != np.arange(len(lines))).astype(float)
    table = LineTable(
        lines=lines,
        family=family,
        harmonic=np.array([line[1] for line in lines], dtype=float),
        sideband=np.array([line[2] for line in lines], dtype=float),
        partner=partner,
        fisher_weights=-2.0 * member,
        counts=member * weight[:, None],
        term_weights=1.0 / weight,
        starts=np.concatenate(([0], np.cumsum(sizes)[:-1])).astype(int),
        pair_family=np.array([len(ss) > 1 for _, _, ss in layout]),
        pair_weights=-2.0 * member * pair[:, None],
        pair_counts=member * (weight * pair)[:, None],
    )
    _read_only(table.family, table.harmonic, table.sideband, table.partner)
    _read_only(table.fisher_weights, table.counts, table.term_weights, table.starts)
    _read_only(table.pair_family, table.pair_weights, table.pair_counts)
    return table


@functools.lru_cache(maxsize=64)
def comb_grid(n_combs: int, low: float, high: float) -> np.ndarray:
    """Relative fundamentals f'/f_d of the ``n_combs`` candidate combs, ``low`` .. ``high``."""
    relative = np.linspace(low, high, n_combs) if n_combs > 1 else np.ones(1)
    relative.flags.writeable = False
    return relative


def log_tail_median_ratio(s: np.ndarray, n: int) -> np.ndarray:
    """ln P(X > s M), X ~ Exp(1), M the k-th (k = ceil(n/2)) order statistic of n iid Exp(1).

    Exactly, ln P = sum_{i=n-k+1..n} ln(i / (i + s)); the sum is taken as the integral of
    its terms from n - k + 1/2 to n + 1/2 (midpoint rule), F(t) = t ln t - (t + s) ln(t + s),
    whose error in ln P is below 1e-3 for n >= 41 and falls as 1/n^2.
    """
    k = (n + 1) // 2
    hi, lo = n + 0.5, n - k + 0.5
    upper = s + hi
    lower = s + lo
    out = np.log(lower)
    out *= lower
    term = np.log(upper)
    term *= upper
    out -= term
    out += hi * math.log(hi) - lo * math.log(lo)
    return out


def log_tail_sum_median_ratio(s: np.ndarray, k: np.ndarray, n: int) -> np.ndarray:
    """ln P(G > s M), G the sum of ``k`` iid Exp(1) bins (Gamma(k)), M the median order
    statistic of n iid Exp(1) (k = 1: ``log_tail_median_ratio``), for integer 1 <= k <= 6.

    With L(t) = E[exp(-t M)] = prod_i a_i / (a_i + t) (Renyi: M = sum_i Z_i / a_i, a_i the
    n - ceil(n/2) + 1 .. n), and P(G > x) = exp(-x) sum_{l<k} x^l / l!,
    P = sum_{l<k} s^l / l! (-1)^l L^(l)(s) = L(s) sum_{l<k} s^l / l! D_l, D_l = (-1)^l L^(l) / L
    the complete Bell polynomial of the cumulants kappa_p = (p - 1)! sum_i (a_i + s)^-p
    (D_{l+1} = sum_i C(l, i) kappa_{i+1} D_{l-i}); the sums over i are taken as integrals
    by the midpoint rule, as in ``log_tail_median_ratio``.
    """
    m = (n + 1) // 2
    hi, lo = n + 0.5, n - m + 0.5
    top = int(np.max(k, initial=1))
    kappa = [np.log((s + hi) / (s + lo))]
    for p in range(2, top):
        kappa.append(math.factorial(p - 2) * ((s + lo) ** (1 - p) - (s + hi) ** (1 - p)))
    d = [np.ones_like(s)]
    for ell in range(top - 1):
        d.append(np.asarray(sum(math.comb(ell, i) * kappa[i] * d[ell - i] for i in range(ell + 1))))
    total = np.zeros_like(s)
    term = np.ones_like(s)
    for ell in range(top):
        total += np.where(k > ell, term * d[ell], 0.0)
        term = term * s / (ell + 1)
    return log_tail_median_ratio(s, n) + np.log(total)


def log_chi2_sf_even(x: np.ndarray, j: np.ndarray) -> np.ndarray:
    """ln P(chi2 with 2j degrees of freedom > x) for integer j >= 1, i.e. ln Q(j, x/2) with Q
    the regularized upper incomplete gamma function (``scipy.special.gammaincc``); where Q
    underflows (below 1e-300: very strong evidence), the exact series
    P = exp(-x/2) sum_{i<j} (x/2)^i / i!, summed in the log domain."""
    half = np.asarray(x, dtype=float) / 2
    q = gammaincc(j, half)
    out = np.log(np.maximum(q, 1e-300))
    small = q < 1e-300
    if small.any():
        out[small] = _log_poisson_series(half[small], np.broadcast_to(j, half.shape)[small])
    return out


def _log_poisson_series(half: np.ndarray, j: np.ndarray) -> np.ndarray:
    """ln(exp(-h) sum_{i<j} h^i / i!) for 1-D ``half`` = h > 0 and integer j >= 1, in logs."""
    n_terms = max(int(j.max()), 1)
    i = np.arange(n_terms)
    terms = i * np.log(half[:, None]) - LOG_FACTORIAL[:n_terms]
    terms = np.where(i < j[:, None], terms, -np.inf)
    terms[:, 0] = 0.0
    top = terms.max(axis=1)
    return top + np.log(np.exp(terms - top[:, None]).sum(axis=1)) - half


TABLE_STEP = 1.0 / 64  # grid step of the tail tables (ratio, or Fisher sum / 8)
TABLE_POINTS = 4097
CHI2_SCALE = 8.0  # the chi-square table runs over Fisher sums 0 .. 512
CHI2_MAX_LINES = 16
# beyond them, far tables: the line tail over ln(ratio) from ln 64 in steps of 1/256 (to a
# ratio of 5.7e8), the chi-square tail over Fisher sums from 512 in steps of 2 (to 8 704);
# both tails are smooth there (ln P ~ -k ln s, ~ -x/2 + (j-1) ln x): linear interpolation
# errs by below 1e-4 in ln p, as in the tables they continue
# (``tests/backend/detection/test_statistics.py``)
FAR_LOG_STEP = 1.0 / 256
FAR_CHI2_STEP = 2.0
LINE_TABLE_TOP = (TABLE_POINTS - 1) * TABLE_STEP
CHI2_TABLE_TOP = (TABLE_POINTS - 1) * TABLE_STEP * CHI2_SCALE
CHI2_FAR_TOP = CHI2_TABLE_TOP + (TABLE_POINTS - 1) * FAR_CHI2_STEP


def _tail_table(rows: list[np.ndarray]) -> np.ndarray:
    """A table (rows of TABLE_POINTS values) flattened, each value packed with the
    difference to the next one (the slope of the linear interpolation) as one complex
    number value + 1j slope, so an interpolation reads one element per point (read-only)."""
    values = np.array(rows).ravel()
    table = np.zeros(values.size, dtype=complex)
    table.real = values
    table.imag[:-1] = np.diff(values)
    table.flags.writeable = False
    return table


@functools.lru_cache(maxsize=8)
def _sum_tail_table(n: int) -> np.ndarray:
    """ln P(Gamma(k) > s M) (``log_tail_sum_median_ratio``) for k = 1 .. MAX_WIDTH (rows
    k - 1) at s = 0, TABLE_STEP, .., 64 (``_tail_table``)."""
    s = np.arange(TABLE_POINTS) * TABLE_STEP
    rows = [log_tail_sum_median_ratio(s, np.full(s.shape, k), n) for k in range(1, MAX_WIDTH + 1)]
    return _tail_table(rows)


@functools.lru_cache(maxsize=8)
def _sum_tail_far_table(n: int) -> np.ndarray:
    """The same at ln s = ln 64, ln 64 + FAR_LOG_STEP, .. (``_tail_table``)."""
    s = LINE_TABLE_TOP * np.exp(np.arange(TABLE_POINTS) * FAR_LOG_STEP)
    rows = [log_tail_sum_median_ratio(s, np.full(s.shape, k), n) for k in range(1, MAX_WIDTH + 1)]
    return _tail_table(rows)


@functools.lru_cache(maxsize=1)
def _chi2_tail_table() -> np.ndarray:
    """ln P(chi2(2 j) > x) (``log_chi2_sf_even``) for j = 1 .. CHI2_MAX_LINES (rows j - 1)
    at x = 0, CHI2_SCALE * TABLE_STEP, .., 512 (``_tail_table``)."""
    x = np.arange(TABLE_POINTS) * (TABLE_STEP * CHI2_SCALE)
    rows = [log_chi2_sf_even(x, np.full(x.shape, j)) for j in range(1, CHI2_MAX_LINES + 1)]
    return _tail_table(rows)


@functools.lru_cache(maxsize=1)
def _chi2_tail_far_table() -> np.ndarray:
    """The same at x = 512, 512 + FAR_CHI2_STEP, .. (``_tail_table``)."""
    x = CHI2_TABLE_TOP + np.arange(TABLE_POINTS) * FAR_CHI2_STEP
    rows = [log_chi2_sf_even(x, np.full(x.shape, j)) for j in range(1, CHI2_MAX_LINES + 1)]
    return _tail_table(rows)


def _interpolate(
    table: np.ndarray, position: np.ndarray, offset: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Linear interpolation of ``table`` (``_tail_table``) at grid ``position`` (>= 0) of the
    row starting at ``offset`` (row * TABLE_POINTS; broadcast against ``position``); and
    where the position lies beyond the grid (those take a far table or the exact function;
    of ``position``'s shape, to be broadcast against the values)."""
    beyond = position >= TABLE_POINTS - 1
    i = np.minimum(position, TABLE_POINTS - 2).astype(np.intp)
    fraction = np.subtract(position, i, dtype=float)  # the fraction of the step
    i = np.add(i, offset, dtype=np.intp)
    at = table.take(i)
    out = fraction * at.imag
    out += at.real
    return out, beyond


def line_log_p(ratio: np.ndarray, width: np.ndarray | int, n: int) -> np.ndarray:
    """``log_tail_sum_median_ratio(ratio, width, n)`` from a table (linear interpolation on
    a grid of 1/64: error below 1e-4 in ln p), beyond the table's ratio 64 from the far
    table (``FAR_LOG_STEP``), exact beyond that. ``ratio`` and ``width`` broadcast against
    each other."""
    ratio = np.asarray(ratio, dtype=float)
    width = np.asarray(width)
    offset = (width - 1) * TABLE_POINTS
    out, beyond = _interpolate(_sum_tail_table(n), ratio / TABLE_STEP, offset)
    if beyond.any():
        beyond = np.broadcast_to(beyond, out.shape)
        ratios = np.broadcast_to(ratio, out.shape)[beyond]
        offsets = np.broadcast_to(offset, out.shape)[beyond]
        far = np.log(ratios / LINE_TABLE_TOP) / FAR_LOG_STEP
        values, further = _interpolate(_sum_tail_far_table(n), far, offsets)
        if further.any():
            rows = offsets[further] // TABLE_POINTS
            values[further] = log_tail_sum_median_ratio(ratios[further], rows + 1, n)
        out[beyond] = values
    return out


def comb_log_p(fisher: np.ndarray, n_lines: np.ndarray) -> np.ndarray:
    """ln p of Fisher sums ``fisher`` of ``n_lines`` lines (``log_chi2_sf_even``, 0 where
    there is no line), from a table (error below 1e-3 in ln p), beyond its Fisher sum 512
    from the far table (``FAR_CHI2_STEP``), exact beyond that or for more than
    ``CHI2_MAX_LINES`` lines. ``fisher`` and ``n_lines`` broadcast against each other (the
    fallbacks select from both expanded to the common shape)."""
    n_lines = np.asarray(n_lines)
    lines = np.maximum(n_lines, 1).astype(np.intp)
    x = np.maximum(fisher, 0.0)
    offset = (np.minimum(lines, CHI2_MAX_LINES) - 1) * TABLE_POINTS
    out, beyond = _interpolate(_chi2_tail_table(), x / (TABLE_STEP * CHI2_SCALE), offset)
    exact = lines > CHI2_MAX_LINES
    if beyond.any():
        beyond = np.broadcast_to(beyond, out.shape)
        far = (np.broadcast_to(x, out.shape)[beyond] - CHI2_TABLE_TOP) / FAR_CHI2_STEP
        offsets = np.broadcast_to(offset, out.shape)[beyond]
        out[beyond] = _interpolate(_chi2_tail_far_table(), far, offsets)[0]
        exact = exact | (x >= CHI2_FAR_TOP)  # such sums lie beyond the first table too
    if exact.any():
        exact = np.broadcast_to(exact, out.shape)
        sums, counts = np.broadcast_arrays(x, lines)
        out[exact] = log_chi2_sf_even(sums[exact], counts[exact])
    return np.where(n_lines >= 1, out, 0.0)


@dataclass(frozen=True, eq=False)
class CombLayout:
    """Where the lines of every candidate comb fall in the SES: everything of ``scan`` that
    does not depend on the spectrum, for one set of families, nominal shaft rate, SES bin
    step, scan range and SES length (read-only arrays, cached by ``comb_layout``).

    Candidate c scales every line of every family by ``relative[c]`` (the fundamental
    f' = f_d * relative and, for the inner race, the sideband spacing f' / order with it:
    the shaft rate is not known better than the comb); column j is line ``table.lines[j]`` =
    (family name, harmonic, sideband). ``nominal_hz`` (J) are the kinematic lines at the
    nominal shaft rate; ``low_ok`` (J) marks the lines whose whole scan range stays clear
    of DC and ``high_bin`` (J) is the bin it must stay below (compared with each band's SES
    length). ``positions`` (C, J) are the lines in SES bins; line j reads the sum of
    ``width[j]`` consecutive bins from ``start`` (C, J) around its position: 2 for a shaft
    harmonic, 2 h for harmonic h of a defect, at most ``MAX_WIDTH`` (slip wandering within
    the window smears harmonic h of a defect line over about h bins, the 2 nearest hold a
    line between two bins);
    ``reference_orders`` (J) how many shaft orders away a line's shaft-comb references lie
    (1 + the largest sideband of its family); ``reference_free`` (2, J) whether the
    reference below (row 0) and above (row 1) is free of the family's own lines
    (``free_references``); ``shaft`` the index of the shaft family.
    ``multiplicity`` (F) bounds the number of combs of a family that one SES line can enter:
    line j moves by m_j bins from one comb to the next and is read at its two nearest bins,
    so it falls on a given bin in at most 2 / m_j + 1 combs; summed over the family's lines
    (a bin is reached only by the lines whose scan range covers it, so the sum also bounds
    lines read over 2 h bins: ``test_statistics.py``), and at most the number of combs
    times the series each has (4 for a family with sidebands: its pairs, its harmonics at
    a known shaft rate, either side). The series rule needs no more correction than that:
    with its strongest line left out, a comb built on one strong line of another origin is
    noise in its other lines.
    """

    families: tuple[LineFamily, ...]
    table: LineTable
    shaft_hz: float
    step_hz: float
    slip: float
    relative: np.ndarray
    nominal_hz: np.ndarray
    low_ok: np.ndarray
    high_bin: np.ndarray
    positions: np.ndarray
    start: np.ndarray
    width: np.ndarray
    reference_orders: np.ndarray
    reference_free: np.ndarray
    shaft: int
    fault_cols: np.ndarray
    shaft_cols: np.ndarray
    multiplicity: np.ndarray


def scan_range(slip: float, search: float) -> tuple[float, float]:
    """Relative range of the comb scan: the shaft rate within +-``search`` of its nominal
    value and the defect frequency within +-``slip`` of its kinematic value at that rate."""
    return (1 - search) * (1 - slip), (1 + search) * (1 + slip)


@functools.lru_cache(maxsize=64)
def comb_layout(
    families: tuple[LineFamily, ...],
    shaft_hz: float,
    step: float,
    slip: float,
    search: float,
    n_bins: int,
) -> CombLayout:
    """The ``CombLayout`` of ``families`` (the last one the shaft comb) in an SES of
    ``n_bins`` bins of ``step`` Hz, cached. The comb grid spans ``scan_range`` in steps
    that move the highest line by one bin."""
    table = line_table(tuple((f.name, f.harmonics, f.sidebands) for f in families))
    hf = table.harmonic * np.array([f.fault_hz for f in families])[table.family]
    nominal = hf + table.sideband * shaft_hz
    low, high = scan_range(slip, search)
    top = float(nominal.max(initial=0.0)) / step
    relative = comb_grid(max(1, math.ceil((high - low) * top / COMB_STEP_BINS)) + 1, low, high)
    positions = relative[:, None] * nominal / step
    shaft = len(families) - 1
    width = np.where(
        table.family == shaft, 2, np.minimum(2 + WIDTH_GROWTH * (table.harmonic - 1), MAX_WIDTH)
    ).astype(int)
    start = np.ceil(positions - width / 2).astype(int)
    start = np.minimum(np.maximum(start, 1), n_bins - 1 - width)
    widest = np.array([max(abs(v) for v in f.sidebands) + 1 for f in families])
    moves = (
        np.maximum(nominal * float(relative[1] - relative[0]) / step, 1e-9)
        if relative.size > 1
        else np.full(nominal.shape, np.inf)
    )
    per_line = np.minimum(2.0 / moves + 1.0, relative.size)
    # the series of a family with sidebands is its pairs or one side's sidebands (3
    # tests of the pairs' positions) or, at a shaft rate the SES shows, its lines; else
    # all its lines
    pairs = table.pair_family[table.family]
    in_series = np.where(pairs, 3.0 * (table.sideband > 0) + 1.0, 1.0)
    series_tests = np.where(table.pair_family, 4.0, 1.0)
    multiplicity = np.minimum(
        np.bincount(table.family, per_line * in_series, minlength=len(families)),
        relative.size * series_tests,
    )
    references = widest[table.family].astype(float)
    layout = CombLayout(
        families=families,
        table=table,
        shaft_hz=shaft_hz,
        step_hz=step,
        slip=slip,
        relative=relative,
        nominal_hz=nominal,
        low_ok=nominal * low / step - 1 >= 1,
        high_bin=nominal * high / step + width,
        positions=positions,
        start=start,
        width=width,
        reference_orders=references,
        reference_free=free_references(families, table, references, shaft_hz / step, width),
        shaft=shaft,
        fault_cols=np.flatnonzero(table.family != shaft),
        shaft_cols=np.flatnonzero(table.family == shaft),
        multiplicity=multiplicity,
    )
    _read_only(nominal, layout.low_ok, layout.high_bin, positions, start, width)
    _read_only(layout.reference_orders, layout.reference_free, layout.fault_cols)
    _read_only(layout.shaft_cols, multiplicity)
    return layout


def free_references(
    families: tuple[LineFamily, ...],
    table: LineTable,
    references: np.ndarray,
    shaft_bins: float,
    width: np.ndarray,
) -> np.ndarray:
    """(2, J): whether the shaft-comb reference of line j ``references[j]`` shaft orders
    below (row 0) and above (row 1) its centre h * k (k = f_d / f_shaft, the family's order)
    is a harmonic the family's own comb leaves free: above order 1/2 (not DC) and farther
    than ``SHARED_BINS`` + half the line's width (``shaft_bins`` bins per shaft order) from
    every line h' * k + s of the family, h' >= 0 (for a family with sidebands h' = 0 is the
    shaft-rate modulation itself, the load zone's line at s * f_shaft). Every candidate comb
    scales its lines and the shaft rate alike, so this does not depend on the candidate. For
    an inner race of order 2 or 3 every shaft harmonic is one of its own lines (h k - 1,
    h k, h k + 1 cover them all): the shaft comb the SES shows is the race's own, and
    measuring its lines against it would explain the comb by itself."""
    free = np.zeros((2, table.family.size), dtype=bool)
    signs = np.array([[-1.0], [1.0]])
    for f, family in enumerate(families[:-1]):
        cols = np.flatnonzero(table.family == f)
        k = family.fault_hz / families[-1].fault_hz
        reach = int(table.harmonic[cols].max()) + math.ceil((references[cols].max() + 2) / k) + 1
        h = np.arange(reach + 1.0)[:, None]
        s = np.array(family.sidebands, dtype=float)[None, :]
        own = np.abs(h * k + s)[(h > 0) | (s != 0)]
        at = table.harmonic[cols] * k + signs * references[cols]  # (2, lines)
        gap = np.abs(at[:, :, None] - own).min(axis=2)
        free[:, cols] = (at > 0.5) & (gap > (SHARED_BINS + width[cols] / 2) / shaft_bins)
    return free


@dataclass(frozen=True, eq=False)
class BandLines:
    """Which lines of a ``CombLayout`` each band's SES holds (read-only, cached by
    ``band_lines``): ``valid`` (B, J) the lines inside each band's SES over the whole scan
    range, ``valid_pairs`` (B, J) the same for both members of a sideband pair;
    ``n_valid`` (B, F) how many lines of each family that makes (a pair once)."""

    valid: np.ndarray
    valid_pairs: np.ndarray
    n_valid: np.ndarray


def counted_lines(counted: np.ndarray, table: LineTable) -> tuple[np.ndarray, np.ndarray]:
    """``counted`` (B, C, J) with a sideband pair's members counted only where both are,
    and the number of lines each comb counts in each family (B, C, F), a pair once."""
    counted = counted & counted.take(table.partner, axis=2)
    return counted, np.rint(counted @ table.counts)


@functools.lru_cache(maxsize=64)
def band_lines(layout: CombLayout, lengths: tuple[int, ...]) -> BandLines:
    """The ``BandLines`` of bands whose SES have ``lengths`` valid bins."""
    ends = np.array(lengths)
    valid = layout.low_ok & (layout.high_bin < ends[:, None])
    valid &= (ends > FLOOR_BLOCK + 1)[:, None]
    pairs = valid & valid[:, layout.table.partner]
    lines = BandLines(valid=valid, valid_pairs=pairs, n_valid=np.rint(pairs @ layout.table.counts))
    _read_only(lines.valid, lines.valid_pairs, lines.n_valid)
    return lines


@dataclass(frozen=True)
class ShaftComb:
    """The shaft comb in each band's SES (B): the relative shaft rate of the best comb, the
    ln p-value of its lines without the strongest one (uncorrected), whether that is
    significant (``present``), and the highest harmonic it counted."""

    relative: np.ndarray
    log_p: np.ndarray
    present: np.ndarray
    top_harmonic: np.ndarray


@dataclass(frozen=True)
class CombScan:
    """Per-line evidence of every candidate comb of ``layout`` in every band of ``power``.

    ``ratio`` (B, C, J) is the larger of the two bins of a line over its floor (over the
    shaft comb's level for a line on a harmonic of a shaft comb that is present),
    ``line_log_p`` its ln p-value, ``log_p`` the same with a sideband pair's members both set
    to the weaker one; ``bands`` says which lines each band's SES holds; ``shaft`` the shaft
    comb of each band; ``floor`` (B, bins) the SES floor of every bin (``floor_curve``) and
    ``cumulative`` (B, bins + 1) the cumulative SES power (``cumulative_power``), for tests
    that read other lines of the same spectra (``wheel.wheel_order_combs``).
    """

    layout: CombLayout
    bands: BandLines
    power: np.ndarray
    floor: np.ndarray
    cumulative: np.ndarray
    ratio: np.ndarray
    log_p: np.ndarray
    line_log_p: np.ndarray
    shaft: ShaftComb

    def best_combs(
        self,
        counted: np.ndarray,
        n_lines: np.ndarray,
        series_families: int = 0,
        harmonic_combs: np.ndarray | None = None,
    ) -> Combs:
        """Best comb of each family in each band over its ``counted`` (B, C, J) lines,
        ``n_lines`` (B, C, F) of them (both from ``counted_lines``): for the first
        ``series_families`` families the comb of the smallest series p-value (``Combs``),
        or where no comb has a series, the one of the smallest p-value; for the others the
        one of the smallest p-value. For a family with sidebands a harmonic series counts
        too in the combs ``harmonic_combs`` (B, C) marks: those whose fundamental lies within
        the slip tolerance of the kinematic frequency at the shaft rate the SES shows.
        """
        t = self.layout.table
        values = np.where(counted, self.log_p, 0.0)
        fisher = values @ t.fisher_weights
        all_log_p = comb_log_p(fisher, n_lines)
        best = np.argmin(all_log_p, axis=1)
        log_p = over_combs(np.minimum, all_log_p)
        series_log_p = np.zeros(log_p.shape)
        f = series_families
        if f:
            end = int(t.starts[f]) if f < t.starts.size else values.shape[2]
            sub = np.s_[:, :, :end]
            weights, pair_weights = t.fisher_weights[:end, :f], t.pair_weights[:end, :f]
            pair_counts, starts, pair_family = (
                t.pair_counts[:end, :f],
                t.starts[:f],
                t.pair_family[:f],
            )
            own, n_own = fisher[:, :, :f], n_lines[:, :, :f]
            terms = values[sub] * (-2.0 * t.term_weights[:end])
            rest = own - np.maximum.reduceat(terms, starts, axis=2)
            n_series = n_own - 1
            # the candidate series (B, C, f, K), their tails in one evaluation: the comb
            # without its strongest line; for families with sidebands also their sideband
            # pairs, the harmonics at a known shaft rate, and either side's sidebands
            sums, counts = [rest], [n_series]
            if pair_family.any():
                sums.append(values[sub] @ pair_weights)
                counts.append(np.rint(counted[sub] @ pair_counts))
                if harmonic_combs is not None and harmonic_combs.any():
                    sums.append(rest)
                    counts.append(np.where(harmonic_combs[:, :, None], n_series, 0))
                for sign in (-1.0, 1.0):
                    side = counted[sub] & (t.sideband[:end] * sign > 0)
                    side_values = np.where(side, self.line_log_p[sub], 0.0)
                    side_sum = side_values @ weights
                    side_values *= -2.0
                    side_sum -= np.maximum.reduceat(side_values, starts, axis=2)
                    sums.append(side_sum)
                    counts.append(np.rint(2.0 * (side @ pair_counts)) - 1)
            candidates = comb_log_p(np.stack(sums, axis=3), np.stack(counts, axis=3))
            found = np.argmin(candidates, axis=1)  # (B, f, K)
            found_log_p = over_combs(np.minimum, candidates)
            series_best, series = found[:, :, 0], found_log_p[:, :, 0]
            if pair_family.any():
                # the strongest of the sideband series (the harmonics at a known shaft
                # rate and the sides replace the pairs only where stronger)
                pair_best, pair_log_p = found[:, :, 1], found_log_p[:, :, 1]
                for k in range(2, len(sums)):
                    better = found_log_p[:, :, k] < pair_log_p
                    pair_best = np.where(better, found[:, :, k], pair_best)
                    pair_log_p = np.where(better, found_log_p[:, :, k], pair_log_p)
                n_sides = np.maximum(counts[-2], counts[-1])
                n_series = np.where(pair_family, np.maximum(n_series, n_sides), n_series)
                series_best = np.where(pair_family, pair_best, series_best)
                series = np.where(pair_family, pair_log_p, series)
            has_series = over_combs(np.maximum, n_series) >= 1
            chosen = np.where(has_series, series_best, best[:, :f])
            rows = np.arange(chosen.shape[0])[:, None]
            chosen_log_p = all_log_p[rows, chosen, np.arange(f)[None, :]]
            best[:, :f] = chosen
            log_p[:, :f] = np.where(has_series, chosen_log_p, log_p[:, :f])
            series_log_p[:, :f] = np.where(has_series, series, 0.0)
        rows = np.arange(best.shape[0])[:, None]
        cols = np.arange(best.shape[1])[None, :]
        return Combs(
            best=best, log_p=log_p, series_log_p=series_log_p, n_lines=n_lines[rows, best, cols]
        )


def over_combs(reduce: np.ufunc, values: np.ndarray) -> np.ndarray:
    """``reduce`` (``np.minimum``, ``np.maximum``) of ``values`` (B, C, ...) over its combs
    (axis 1). numpy reduces over a middle axis followed by short ones several times slower
    than over the last (45 against 14 us for (11, 107, 5) values): for more than one band
    the combs are moved last first (a copy; the same values, min and max being exact)."""
    if values.shape[0] == 1:
        return reduce.reduce(values, axis=1)
    return reduce.reduce(np.ascontiguousarray(np.moveaxis(values, 1, -1)), axis=-1)


@dataclass(frozen=True)
class Combs:
    """The best comb of each family in each band (B, F): its index, the ln Fisher p-value
    of all its counted lines, ``series_log_p`` that of its series (0 where it has none):
    the series rule says a race fault makes a harmonic series, or harmonics with shaft
    sidebands, not one line; for a family without sidebands (outer race) the series is
    the comb without its strongest line, for one with sidebands (inner race) the
    sidebands of one side (the better of the two), without the strongest: the modulation
    at the shaft rate that makes an inner-race defect an inner-race defect, which a
    periodic source of another origin lacks; or its sideband pairs (a pair counts through
    its weaker member, so one line makes no pair), whichever is stronger; and its number
    of counted lines (a sideband pair once)."""

    best: np.ndarray
    log_p: np.ndarray
    series_log_p: np.ndarray
    n_lines: np.ndarray


def floor_curve(power: np.ndarray) -> np.ndarray:
    """The SES floor of every bin (B, bins): the median of each block of ``FLOOR_BLOCK``
    consecutive bins from bin 1, interpolated linearly between the blocks' centres (flat
    beyond the first and last), so a slowly varying floor (the SES of band-limited noise
    falls linearly with the frequency) is followed without a bias at the blocks' edges.
    Bins beyond a band's SES are +inf, so blocks there have an infinite floor."""
    n_bands, n_bins = power.shape
    n_blocks = (n_bins - 1) // FLOOR_BLOCK
    if n_blocks == 0:
        return np.full(power.shape, np.inf)
    used = power[:, 1 : 1 + n_blocks * FLOOR_BLOCK].reshape(n_bands, n_blocks, FLOOR_BLOCK)
    medians = np.partition(used, FLOOR_BLOCK // 2, axis=2)[:, :, FLOOR_BLOCK // 2]
    centres = 1 + FLOOR_BLOCK // 2 + FLOOR_BLOCK * np.arange(n_blocks)
    bins = np.arange(n_bins)
    out = np.empty(power.shape)
    for b in range(n_bands):
        finite = np.isfinite(medians[b])
        if not finite.any():
            out[b] = np.inf
            continue
        known = centres[finite]
        out[b] = np.interp(bins, known, medians[b, finite])
        out[b, known[-1] + FLOOR_BLOCK // 2 + 1 :] = np.inf
    return out


def shaft_comb(
    layout: CombLayout, valid: np.ndarray, log_p: np.ndarray, present_log_p: float
) -> ShaftComb:
    """The best shaft comb of each band from the ln p-values (B, C, K) of its lines: its
    Fisher p-value without its strongest line (a single line is no comb), significant when
    below ``present_log_p`` after the correction for its C combs and B bands."""
    cols = layout.shaft_cols
    counted = valid[:, None, cols]
    terms = np.where(counted, -2.0 * log_p, 0.0)
    n = counted.sum(axis=2) - 1
    rest = terms.sum(axis=2) - terms.max(axis=2)
    comb_p = comb_log_p(rest, n)
    best = np.argmin(comb_p, axis=1)
    best_log_p = comb_p[np.arange(best.size), best]
    corrections = math.log(layout.relative.size * max(best.size, 1))
    harmonics = layout.table.harmonic[cols]
    top = np.where(valid[:, cols], harmonics, 0.0).max(axis=1, initial=0.0)
    return ShaftComb(
        relative=layout.relative[best],
        log_p=best_log_p,
        present=best_log_p + corrections < present_log_p,
        top_harmonic=top,
    )


def cumulative_power(power: np.ndarray) -> np.ndarray:
    """Cumulative sums of the SES power of each band, (B, bins + 1), 0 first, so that the
    sum of bins start .. start + width - 1 is c[start + width] - c[start] (bins beyond a
    band's SES, +inf, count as 0: no valid line reads them)."""
    finite = np.where(np.isfinite(power), power, 0.0)
    cumulative = np.zeros((power.shape[0], power.shape[1] + 1))
    np.cumsum(finite, axis=1, out=cumulative[:, 1:])
    return cumulative


def window_sum(cumulative: np.ndarray, start: np.ndarray, width: np.ndarray) -> np.ndarray:
    """Sums of ``width`` bins from ``start`` of each band of ``cumulative`` (B, *start.shape)."""
    ends = np.take(cumulative, start + width, axis=1)
    ends -= np.take(cumulative, start, axis=1)
    return ends


def scan(
    ses: EnvelopeSpectra,
    families: tuple[LineFamily, ...],
    shaft_hz: float,
    slip: float,
    search: float,
    shaft_probability: float,
) -> CombScan:
    """Evidence of every line of every candidate comb in every band (module docstring);
    the last family is the shaft comb, present in a band at ``shaft_probability``."""
    power = ses.power
    step = float(ses.frequency_hz[1])
    n_bins = power.shape[1]
    layout = comb_layout(families, shaft_hz, step, slip, search, n_bins)
    bands = band_lines(layout, tuple(ses.lengths.tolist()))
    floor = floor_curve(power)
    floors = np.take(floor, layout.start, axis=1)
    np.maximum(floors, 1e-300, out=floors)
    cumulative = cumulative_power(power)
    line = window_sum(cumulative, layout.start, layout.width)
    ratio = np.divide(line, floors, out=np.zeros_like(line), where=bands.valid[:, None, :])
    log_p = line_log_p(ratio, layout.width, FLOOR_BLOCK)
    shaft_log_p = log_p[:, :, layout.shaft_cols]
    comb = shaft_comb(layout, bands.valid, shaft_log_p, math.log(shaft_probability))
    present = np.flatnonzero(comb.present)
    if present.size:
        _divide_by_shaft_level(
            layout,
            cumulative[present],
            floors[present],
            ratio,
            present,
            comb.relative[present],
            shaft_uncertainty(layout, comb)[present],
        )
        # the fault lines of those bands anew (the shaft lines' ratios are unchanged)
        at = np.ix_(present, np.arange(ratio.shape[1]), layout.fault_cols)
        log_p[at] = line_log_p(ratio[at], layout.width[layout.fault_cols], FLOOR_BLOCK)
    return CombScan(
        layout=layout,
        bands=bands,
        power=power,
        floor=floor,
        cumulative=cumulative,
        ratio=ratio,
        log_p=np.maximum(log_p, log_p.take(layout.table.partner, axis=2)),
        line_log_p=log_p,
        shaft=comb,
    )


def _divide_by_shaft_level(
    layout: CombLayout,
    cumulative: np.ndarray,
    floors: np.ndarray,
    ratio: np.ndarray,
    bands: np.ndarray,
    relative: np.ndarray,
    uncertainty: np.ndarray,
) -> None:
    """In the ``bands`` whose shaft comb is present (``cumulative`` and ``floors`` of those
    bands, the comb at ``relative`` times the nominal shaft rate, to within the relative
    ``uncertainty``), a fault line within ``SHARED_BINS`` plus k times that uncertainty of
    shaft harmonic k is measured against the shaft comb's level beside it: the SES (summed
    over the line's width) at the shaft harmonics ``reference_orders`` below and above the
    line's centre (the harmonic of its family's comb), those of them that no line of that
    comb occupies (``CombLayout.reference_free``; a line with neither free is not
    discounted: the shaft comb is then its own comb); where that level exceeds what noise
    gives on average (width / ln 2 times the median floor) the line's ratio is divided by
    the excess. A shaft-synchronous modulation (unbalance, looseness, a wheel flat) raises
    its neighbouring harmonics alike and so explains the line; a defect line standing above
    them is evidence. In place on ``ratio``."""
    cols = layout.fault_cols
    s = (relative * layout.shaft_hz / layout.step_hz)[:, None, None]
    pos = layout.positions[None, :, cols]
    k = np.rint(pos / s)
    spread = SHARED_BINS + k * s * uncertainty[:, None, None]
    near = (np.abs(pos - k * s) <= spread) & (k >= 1)
    if not near.any():
        return
    width = layout.width[cols]
    centre = pos - layout.table.sideband[cols] * s
    last = cumulative.shape[1] - 1 - width
    level = np.zeros(near.shape)
    rows = np.arange(bands.size)[:, None, None]
    for row, sign in enumerate((-1.0, 1.0)):
        at = centre + sign * layout.reference_orders[cols] * s
        first = np.minimum(np.maximum(np.ceil(at - width / 2).astype(int), 1), last)
        got = cumulative[rows, first + width] - cumulative[rows, first]
        np.maximum(level, np.where(layout.reference_free[row, cols], got, 0.0), out=level)
    level /= floors[:, :, cols]
    level *= math.log(2) / width
    sub = ratio[bands][:, :, cols]
    ratio[np.ix_(bands, np.arange(ratio.shape[1]), cols)] = np.where(
        near, sub / np.maximum(level, 1.0), sub
    )


@dataclass(frozen=True)
class Evaluation:
    """The best comb of every family in every band, (B, F), its ln p-value (uncorrected),
    and ``series_log_p`` that of its series (``Combs``), the (B, C, J) shared-line mask,
    the number of combs scanned in each band (B, the Bonferroni factor of ``log_p``),
    ``multiplicity`` (B, F) the most of them one line can belong to (that of
    ``series_log_p``, see ``CombLayout``), ``decision`` (B, F) the ln of the larger of the
    two corrected p-values (without the factor common to all bands) and ``tested`` (B, F):
    the most lines any comb of the family counted in the band (fewer than 2: the family was
    not tested there as a series, its lines lying outside the band's SES or on lines the
    competing race explains). ``evaluated`` (B): the bands evaluated in full; in the others
    (``decision_bound``) ``decision`` holds a lower bound of it above the smallest decision
    of an evaluated band, so they cannot be chosen, and the other fields are 0."""

    best: np.ndarray
    log_p: np.ndarray
    series_log_p: np.ndarray
    shared: np.ndarray
    n_combs: np.ndarray
    multiplicity: np.ndarray
    tested: np.ndarray
    decision: np.ndarray
    evaluated: np.ndarray


@functools.lru_cache(maxsize=16)
def _rival_columns(
    table: LineTable, names: tuple[str, ...], competitors: tuple[tuple[str, str], ...]
) -> tuple[np.ndarray, np.ndarray]:
    """Columns of the families that have a competitor, and the competitor's family index."""
    cols = [np.flatnonzero(table.family == names.index(name)) for name, _ in competitors]
    rivals = [
        np.full(c.size, names.index(rival)) for c, (_, rival) in zip(cols, competitors, strict=True)
    ]
    columns, rival = np.concatenate(cols), np.concatenate(rivals)
    _read_only(columns, rival)
    return columns, rival


TABLE_ERROR = 0.01  # above the tail tables' error in ln p (``comb_log_p``)
# ``evaluate`` leaves bands out only when the strongest band's bound lies below this (ln):
# in a window without strong evidence every band's bound lies below the best decision,
# and selecting rows would cost more than it saves
PRUNING_BOUND = -20.0
# the first pass takes the bands whose bound lies below max(guess * GUESS_FRACTION,
# guess + 3) (ln): a second pass costs more than a few bands more in the first
GUESS_FRACTION = 1 / 3


def decision_bound(plain_fisher: np.ndarray, n_combs: np.ndarray, n_families: int) -> np.ndarray:
    """A lower bound (B) of each band's smallest ``Evaluation.decision`` over its first
    ``n_families`` families, whatever lines are shared: from the Fisher sums (B, C, F) of
    all the band's lines of every comb. A comb's counted lines are a subset S of them (a
    sideband pair as one term, -4 ln of its weaker member's p), so its Fisher sum x_S is at
    most the sum x of all; chi2(2 |S|) is stochastically larger than chi2(2), so
    ln P(chi2(2 |S|) > x_S) >= ln P(chi2(2) > x) = -x / 2 (and 0 >= -x / 2 for no line);
    the decision is at least the comb's ln p plus ln(combs), and ``comb_log_p``'s tables
    err by less than ``TABLE_ERROR``."""
    strongest = over_combs(np.maximum, plain_fisher)[:, :n_families].max(axis=1)
    return -0.5 * strongest + np.log(n_combs) - TABLE_ERROR


def evaluate(
    evidence: CombScan,
    competitors: dict[str, str],
    rival_log_p: float = 0.0,
    explained: np.ndarray | None = None,
) -> Evaluation:
    """Best comb of each family in each band; a family named in ``competitors`` loses the
    lines near its competitor's best comb, where that comb's ln p-value (uncorrected, all
    its lines) is below ``rival_log_p`` and below the family's own: a comb that is no
    evidence explains nothing, and of two combs sharing lines the weaker loses them.

    A line is near a comb of fundamental g when within ``SHARED_BINS`` + k * g * slip / 2 of
    some k * g + s * f_shaft, k >= 1, s in -1..1 (f_shaft the shaft rate of that comb): the
    lines of a real defect are smeared by the slip wandering within the window (by up to
    half the slip tolerance), and the more so the higher the harmonic, so a strong rival's
    higher harmonics (beyond those tested) are not taken for this family's lines.
    ``explained`` (B, C, J) marks lines shared for another cause (``wheel_order_lines``).

    The band chosen is the one of the smallest ``decision`` over the families of
    ``competitors`` (the first ones): a band whose ``decision_bound`` exceeds that of an
    evaluated band cannot be it and is not evaluated further (``Evaluation.evaluated``),
    where the strongest band's bound lies below ``PRUNING_BOUND``.
    First evaluated: the band of the smallest bound (the largest Fisher sum over all its
    lines) and every band whose bound lies below a guess of that band's decision
    (``_decision_estimate``) with a margin; then, if needed, every band whose bound lies
    below the smallest decision found. Every band's evaluation is its own (the arrays' rows), so
    the bands evaluated get the values a full evaluation gives them."""
    layout, bands = evidence.layout, evidence.bands
    t = layout.table
    n_bands = bands.valid.shape[0]
    n_combs = np.full(n_bands, layout.relative.size)
    # every line in the band (its pair partner too), the same for every comb
    shape = evidence.log_p.shape
    plain = np.broadcast_to(bands.valid_pairs[:, None, :], shape)
    plain_fisher = np.where(plain, evidence.log_p, 0.0) @ t.fisher_weights
    f = len(competitors)
    multiplicity = np.broadcast_to(
        layout.multiplicity[None, :], (n_bands, layout.multiplicity.size)
    )
    bound = decision_bound(plain_fisher, n_combs, f) if n_bands > 1 else None
    first = int(np.argmin(bound)) if bound is not None else 0
    if bound is None or bound[first] >= PRUNING_BOUND:
        todo = np.ones(n_bands, dtype=bool)
    else:
        guess = _decision_estimate(evidence, plain_fisher, n_combs, multiplicity, f, first)
        # the guess errs by a few units (shared lines, the inner race's series of sideband
        # pairs): the first pass takes the bands within a margin of it, so that a second
        # pass (a few hundred numpy calls) is rarely needed
        todo = bound <= max(guess * GUESS_FRACTION, guess + 3)
        todo[first] = True
    if bound is None or todo.all():  # every band: no rows to select and copy
        return _evaluate_bands(
            evidence, competitors, rival_log_p, explained, plain_fisher, multiplicity
        )
    families = plain_fisher.shape[2]
    out = Evaluation(
        best=np.zeros((n_bands, families), dtype=np.intp),
        log_p=np.zeros((n_bands, families)),
        series_log_p=np.zeros((n_bands, families)),
        shared=np.zeros(shape, dtype=bool),
        n_combs=n_combs,
        multiplicity=multiplicity,
        tested=np.zeros((n_bands, families)),
        decision=np.zeros((n_bands, families)),
        evaluated=np.zeros(n_bands, dtype=bool),
    )
    while todo.any():
        rows = np.flatnonzero(todo)
        part = _evaluate_bands(
            evidence, competitors, rival_log_p, explained, plain_fisher, multiplicity, rows
        )
        for name in ("best", "log_p", "series_log_p", "shared", "tested", "decision"):
            getattr(out, name)[rows] = getattr(part, name)
        out.evaluated[rows] = True
        best = float(out.decision[out.evaluated, :f].min())
        todo = ~out.evaluated & (bound <= best)
    out.decision[~out.evaluated, :] = bound[~out.evaluated, None]
    return out


def _plain_combs(
    evidence: CombScan, plain_fisher: np.ndarray, rows: np.ndarray | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The best comb over all lines (b, F) of the bands ``rows`` (all for None) and its ln
    p-value, from their Fisher sums ``plain_fisher`` (B, C, F) over all lines."""
    n_valid = evidence.bands.n_valid
    if rows is not None:
        plain_fisher, n_valid = plain_fisher[rows], n_valid[rows]
    log_p = comb_log_p(plain_fisher, n_valid[:, None, :])
    return np.argmin(log_p, axis=1), over_combs(np.minimum, log_p)


def _decision_estimate(
    evidence: CombScan,
    plain_fisher: np.ndarray,
    n_combs: np.ndarray,
    multiplicity: np.ndarray,
    n_families: int,
    band: int,
) -> float:
    """A guess of the smallest decision of ``band`` over its first ``n_families`` families,
    from its best comb over all lines (``_plain_combs``): the larger of that comb's
    corrected p-value and that of its lines without the strongest. It only orders
    ``evaluate``'s work (which bands are evaluated first)."""
    t = evidence.layout.table
    best, log_p = (
        a[0, :n_families] for a in _plain_combs(evidence, plain_fisher, np.array([band]))
    )
    cols = np.flatnonzero(t.family < n_families)
    line_log_p = evidence.log_p[band, best[t.family[cols]], cols]
    terms = np.where(evidence.bands.valid_pairs[band, cols], line_log_p, 0.0)
    terms *= -2.0 * t.term_weights[cols]
    strongest = np.maximum.reduceat(terms, t.starts[:n_families])
    fisher = plain_fisher[band, best, np.arange(n_families)]
    series = comb_log_p(fisher - strongest, evidence.bands.n_valid[band, :n_families] - 1)
    return float(
        np.maximum(
            log_p + math.log(n_combs[band]),
            series + np.log(multiplicity[band, :n_families]),
        ).min()
    )


def _evaluate_bands(
    evidence: CombScan,
    competitors: dict[str, str],
    rival_log_p: float,
    explained: np.ndarray | None,
    plain_fisher: np.ndarray,
    multiplicity: np.ndarray,
    rows: np.ndarray | None = None,
) -> Evaluation:
    """``evaluate``'s work for the bands ``rows`` (all for None), their ``Evaluation``
    (``plain_fisher`` (B, C, F) the Fisher sums of every comb over all its lines,
    ``multiplicity`` (B, F) that of ``Evaluation``)."""
    layout, bands = evidence.layout, evidence.bands
    best_plain, plain_log_p = _plain_combs(evidence, plain_fisher, rows)
    sub = evidence
    valid_pairs, shaft = bands.valid_pairs, evidence.shaft
    if rows is not None:
        sub = replace(evidence, log_p=evidence.log_p[rows], line_log_p=evidence.line_log_p[rows])
        valid_pairs, multiplicity = valid_pairs[rows], multiplicity[rows]
        shaft = ShaftComb(
            shaft.relative[rows], shaft.log_p[rows], shaft.present[rows], shaft.top_harmonic[rows]
        )
        explained = explained[rows] if explained is not None else None
    shape = sub.log_p.shape
    plain = np.broadcast_to(valid_pairs[:, None, :], shape)
    names = tuple(family.name for family in layout.families)
    cols, rival = _rival_columns(layout.table, names, tuple(competitors.items()))
    shared = np.zeros(shape, dtype=bool)
    own = layout.table.family[cols]
    rival_p = plain_log_p[:, rival]
    strong = (rival_p < rival_log_p) & (rival_p < plain_log_p[:, own])  # (B, K)
    # only the columns whose rival is strong in some band can lose lines
    some = strong.any(axis=0)
    if some.any():
        cols, rival, strong = cols[some], rival[some], strong[:, some]
        rival_hz = np.array([family.fault_hz for family in layout.families])[rival]
        scale = layout.relative[best_plain[:, rival]] / layout.step_hz  # (B, K)
        g = (rival_hz * scale)[:, None, :]
        spacing = (layout.shaft_hz * scale)[None, :, None, :]
        shifts = SIDEBAND_SHIFTS[:, None, None, None] * spacing
        shifted = layout.positions[None, None, :, cols] - shifts
        k = np.maximum(np.rint(shifted / g), 1)
        tolerance = SHARED_BINS + k * g * (0.5 * layout.slip)
        near = (np.abs(shifted - k * g) - tolerance).min(axis=0) <= 0
        shared[:, :, cols] = near & strong[:, None, :]
    if explained is not None:
        shared |= explained
    counted, n_lines = counted_lines(plain & ~shared, layout.table)
    combs = sub.best_combs(counted, n_lines, len(competitors), _combs_of_known_shaft(layout, shaft))
    n_combs = np.full(shape[0], layout.relative.size)
    decision = np.maximum(
        combs.log_p + np.log(n_combs)[:, None], combs.series_log_p + np.log(multiplicity)
    )
    return Evaluation(
        best=combs.best,
        log_p=combs.log_p,
        series_log_p=combs.series_log_p,
        shared=shared,
        n_combs=n_combs,
        multiplicity=multiplicity,
        tested=over_combs(np.maximum, n_lines),
        decision=decision,
        evaluated=np.ones(shape[0], dtype=bool),
    )


def shaft_uncertainty(layout: CombLayout, comb: ShaftComb) -> np.ndarray:
    """Relative uncertainty of the shaft comb's rate in each band (B): a bin at its highest
    counted harmonic (each line is read over two bins), or the comb grid's step if larger."""
    grid = float(layout.relative[1] - layout.relative[0]) if layout.relative.size > 1 else 0.0
    shaft_bins = layout.shaft_hz / layout.step_hz
    return np.maximum(grid, 1.0 / (np.maximum(comb.top_harmonic, 1.0) * shaft_bins))


def _combs_of_known_shaft(layout: CombLayout, comb: ShaftComb) -> np.ndarray:
    """(B, C): in the bands whose SES shows the shaft comb, the combs whose fundamental lies
    within the slip tolerance (widened by the rate's uncertainty) of the kinematic
    frequency at the shaft rate it shows; no comb elsewhere."""
    half = layout.slip + shaft_uncertainty(layout, comb)
    inside = (
        np.abs(layout.relative[None, :] - comb.relative[:, None]) <= (comb.relative * half)[:, None]
    )
    return inside & comb.present[:, None]


def build_indicators(
    evidence: CombScan,
    evaluation: Evaluation,
    band: int,
    alpha: float,
    alpha_warning: float,
    n_tests: int,
) -> dict[str, Indicator]:
    """The indicators of candidate ``band``, thresholds corrected for ``n_tests`` and the
    combs scanned (the series thresholds for the combs one line can enter)."""
    corrections = n_tests * float(evaluation.n_combs[band])
    threshold = math.log10(corrections / alpha)
    warning = math.log10(corrections / alpha_warning)
    layout = evidence.layout
    t = layout.table
    comb = evaluation.best[band]
    # every line of the band read at its own family's best comb
    at = (comb[t.family], np.arange(t.family.size))
    first = layout.start[at]
    # the largest bin of each line's width (the first of equal ones), all lines at once
    offsets = np.arange(MAX_WIDTH)
    window = np.where(
        offsets < layout.width[:, None],
        evidence.power[band][first[:, None] + np.minimum(offsets, layout.width[:, None] - 1)],
        -np.inf,
    )
    found = ((first + np.argmax(window, axis=1)) * layout.step_hz).tolist()
    ratio_array = evidence.ratio[band][at]
    ratio = ratio_array.tolist()
    p_value = np.exp(evidence.line_log_p[band][at]).tolist()
    shared_array = evaluation.shared[band][at]
    shared = shared_array.tolist()
    valid_array = evidence.bands.valid_pairs[band]
    valid = valid_array.tolist()
    nominal = layout.nominal_hz.tolist()
    amplitude = np.sqrt(math.log(2) * ratio_array)
    counted = valid_array & ~shared_array
    peaks: list[list[HarmonicPeak]] = [[] for _ in layout.families]
    for j, (_, h, s) in enumerate(t.lines):
        if valid[j]:
            peaks[t.family[j]].append(
                HarmonicPeak(h, s, nominal[j], found[j], ratio[j], p_value[j], shared[j])
            )
    out = {}
    ln10 = math.log(10)
    for f, family in enumerate(layout.families[: layout.shaft]):
        score = -float(evaluation.log_p[band, f]) / ln10
        series = -float(evaluation.series_log_p[band, f]) / ln10
        series_corrections = n_tests * float(evaluation.multiplicity[band, f])
        series_threshold = math.log10(series_corrections / alpha)
        series_warning = math.log10(series_corrections / alpha_warning)
        margin = min(score / threshold, series / series_threshold)
        mine = counted & (t.family == f)
        out[family.name] = Indicator(
            name=family.name,
            frequency_hz=family.fault_hz,
            fundamental_hz=family.fault_hz * float(layout.relative[comb[f]]),
            score=score,
            threshold=threshold,
            warning_threshold=warning,
            margin=margin,
            exceeded=margin > 1,
            p_value=min(
                1.0,
                max(corrections * 10.0**-score, series_corrections * 10.0**-series),
            ),
            peaks=tuple(peaks[f]),
            series_score=series,
            series_threshold=series_threshold,
            series_warning_threshold=series_warning,
            warning_margin=min(score / warning, series / series_warning),
            effect_size=float(amplitude[mine].mean()) if mine.any() else 0.0,
        )
    return out
