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

Everything is vectorised over the B candidate bands of a window (axis 0 of the arrays), so
trying many bands costs little more than trying one.

A line that something else explains is no evidence of a defect: a line within two bins of a
shaft harmonic k * f_shaft (unbalance, misalignment and looseness modulate at those), or of a
line (harmonic +- shaft rate) of the best comb of the competing race (e.g. 3 BPFO ~ 2 BPFI
for a 6205 bearing), is reported with ``shared=True`` and left out of the score.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from backend.detection.envelope import EnvelopeSpectra

MIN_NEIGHBOURS = 20
SHARED_BINS = 2.0
LOG_FACTORIAL = np.array([math.lgamma(i + 1.0) for i in range(256)])


@dataclass(frozen=True)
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


@dataclass(frozen=True)
class Indicator:
    """Evidence for one defect frequency in the squared envelope spectrum.

    ``score`` is -log10 of the (uncorrected) Fisher p-value of the best comb's non-shared
    ``peaks``; ``threshold`` and ``warning_threshold`` are log10(corrections / probability);
    ``margin`` = score / threshold (a ratio: above 1 means exceeded); ``p_value`` is the
    corrected probability that noise alone scores as high; ``fundamental_hz`` is the f' of
    the best comb.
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


def log_tail_median_ratio(s: np.ndarray, n: int) -> np.ndarray:
    """ln P(X > s M), X ~ Exp(1), M the k-th (k = ceil(n/2)) order statistic of n iid Exp(1).

    Exactly, ln P = sum_{i=n-k+1..n} ln(i / (i + s)); the sum is taken as the integral of
    its terms from n - k + 1/2 to n + 1/2 (midpoint rule), F(t) = t ln t - (t + s) ln(t + s),
    whose error in ln P is below 1e-3 for n >= 41 and falls as 1/n^2.
    """
    k = (n + 1) // 2
    hi, lo = n + 0.5, n - k + 0.5
    return (
        hi * math.log(hi)
        - lo * math.log(lo)
        - (hi + s) * np.log(hi + s)
        + (lo + s) * np.log(lo + s)
    )


def log_chi2_sf_even(x: np.ndarray, j: np.ndarray) -> np.ndarray:
    """ln P(chi2 with 2j degrees of freedom > x), exactly, for integer j >= 1:
    P = exp(-x/2) sum_{i<j} (x/2)^i / i!, summed in the log domain (no underflow)."""
    half = np.maximum(np.asarray(x, dtype=float), 1e-300)[..., None] / 2
    n_terms = max(int(np.max(j)), 1)
    i = np.arange(n_terms)
    terms = i * np.log(half) - LOG_FACTORIAL[:n_terms]
    terms = np.where(i < np.asarray(j)[..., None], terms, -np.inf)
    terms[..., 0] = 0.0
    top = terms.max(axis=-1)
    return top + np.log(np.exp(terms - top[..., None]).sum(axis=-1)) - half[..., 0]


def _log_tail_of_two(log_p: np.ndarray) -> np.ndarray:
    """ln P(max of two bins above) = ln(1 - (1 - p)^2) = ln p + ln(2 - p), from ln p."""
    return log_p + np.log(2.0 - np.exp(log_p))


def _floors(
    power: np.ndarray, lengths: np.ndarray, centre_bins: np.ndarray, half_bins: np.ndarray
) -> tuple[np.ndarray, int, np.ndarray]:
    """(B, J) median floors, neighbourhood size n and validity of lines at ``centre_bins``.

    Every line gets the 2R + 1 bins around it, R = max(20, 4 * the widest tolerance), the
    window shifted where needed to stay clear of DC and of the end of that band's SES.
    """
    reach = max(MIN_NEIGHBOURS, 4 * math.ceil(float(half_bins.max(initial=0.0))))
    size = 2 * reach + 1
    n_bands = power.shape[0]
    valid = (centre_bins - half_bins >= 1)[None, :] & (
        (centre_bins + half_bins + 1)[None, :] < lengths[:, None]
    )
    valid &= (lengths > size + 1)[:, None]
    if power.shape[1] <= size:
        return np.ones((n_bands, centre_bins.size)), size, valid & False
    last = np.maximum(lengths - size, 1)[:, None]
    start = np.clip(np.rint(centre_bins).astype(int)[None, :] - reach, 1, last)
    offsets = (np.arange(n_bands) * power.shape[1])[:, None, None]
    gathered = power.ravel()[offsets + start[:, :, None] + np.arange(size)]
    floors = np.partition(gathered, reach, axis=2)[:, :, reach]
    return np.where(valid, np.maximum(floors, 1e-300), 1.0), size, valid


@dataclass(frozen=True)
class CombScan:
    """Per-line evidence of every candidate comb in every band, for several families.

    Candidate c puts the fundamental of family F at ``F.fault_hz * relative[c]``; column j is
    line ``lines[j]`` = (family name, harmonic, sideband), the columns of a family contiguous
    from ``starts[f]``. Arrays are (B bands, C combs, J lines), (B, J) or (C, J).
    """

    families: tuple[LineFamily, ...]
    shaft_hz: float
    step_hz: float
    relative: np.ndarray
    lines: tuple[tuple[str, int, int], ...]
    starts: np.ndarray
    positions: np.ndarray
    found: np.ndarray
    ratio: np.ndarray
    log_p: np.ndarray
    line_log_p: np.ndarray
    valid: np.ndarray
    nominal_hz: np.ndarray
    partner: np.ndarray
    weight: np.ndarray

    def best_combs(self, counted: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Best comb of each family in each band over its ``counted`` lines, and its ln
        Fisher p-value, both (B, F). A sideband pair counts once (each member half).

        A comb's p-value falls with its Fisher sum T and rises with its number of lines J, so
        only the largest T for each J can win: the chi-square tail is evaluated for those.
        """
        counted = counted & counted[..., self.partner]
        n_lines = np.rint(np.add.reduceat(counted * self.weight, self.starts, axis=2))
        fisher = -2.0 * np.add.reduceat(np.where(counted, self.log_p, 0.0), self.starts, axis=2)
        js = np.arange(1, max(int(n_lines.max()), 1) + 1)
        per_j = np.where(n_lines[..., None] == js, fisher[..., None], -1.0).max(axis=1)
        log_p = np.where(per_j >= 0, log_chi2_sf_even(per_j, np.broadcast_to(js, per_j.shape)), 0)
        best_j = np.argmin(log_p, axis=-1)
        score = np.where(n_lines == (best_j + 1)[:, None, :], fisher, -1.0)
        best = np.argmax(score, axis=1)
        return best, np.take_along_axis(log_p, best_j[..., None], axis=-1)[..., 0]


def scan(
    ses: EnvelopeSpectra, families: list[LineFamily], shaft_hz: float, slip: float
) -> CombScan:
    """Evidence of every line of every candidate comb in every band (module docstring)."""
    step = float(ses.frequency_hz[1])
    power = ses.power
    lines = tuple((f.name, h, s) for f in families for h, s in f.lines())
    sizes = [len(f.lines()) for f in families]
    f_d = np.repeat([f.fault_hz for f in families], sizes)
    h = np.array([line[1] for line in lines], dtype=float)
    sb = np.array([line[2] for line in lines], dtype=float)
    nominal = h * f_d + sb * shaft_hz
    floors, n_floor, valid = _floors(
        power, ses.lengths, nominal / step, (slip * h * f_d + step) / step
    )
    n_comb = 2 * math.ceil(slip * float(np.max(h * f_d)) / step) + 1
    relative = 1 + slip * np.linspace(-1, 1, n_comb) if slip > 0 else np.ones(1)
    positions = (relative[:, None] * (h * f_d)[None, :] + (sb * shaft_hz)[None, :]) / step
    lo = np.clip(positions.astype(int), 0, power.shape[1] - 2)
    below, above = power[:, lo], power[:, lo + 1]
    found = lo[None, :, :] + (above > below)
    ratio = np.maximum(below, above) / floors[:, None, :]
    ratio = np.where(valid[:, None, :], ratio, 0.0)
    log_p = _log_tail_of_two(log_tail_median_ratio(ratio, n_floor))
    log_p = np.where(valid[:, None, :], log_p, 0.0)
    index = {line: j for j, line in enumerate(lines)}
    partner = np.array([index.get((name, hh, -ss), j) for j, (name, hh, ss) in enumerate(lines)])
    return CombScan(
        families=tuple(families),
        shaft_hz=shaft_hz,
        step_hz=step,
        relative=relative,
        lines=lines,
        starts=np.cumsum([0, *sizes[:-1]]),
        positions=positions,
        found=found,
        ratio=ratio,
        log_p=np.maximum(log_p, log_p[..., partner]),
        line_log_p=log_p,
        valid=valid & valid[:, partner],
        nominal_hz=nominal,
        partner=partner,
        weight=np.where(partner == np.arange(len(lines)), 1.0, 0.5),
    )


def _distance_to_comb(positions: np.ndarray, fundamental: np.ndarray, shaft: float) -> np.ndarray:
    """Distance (bins) of each position to the nearest k * fundamental + s * shaft, s in -1..1.

    ``positions`` is (C, J), ``fundamental`` (B,), all in bins; the result is (B, C, J).
    """
    g = fundamental[:, None, None, None]
    shifted = positions[None, :, :, None] - np.array([-shaft, 0.0, shaft])
    k = np.maximum(np.rint(shifted / g), 1)
    return np.abs(shifted - k * g).min(axis=-1)


@dataclass(frozen=True)
class Evaluation:
    """The best comb of every family in every band, (B, F), its ln p-value (uncorrected),
    the (B, C, J) shared-line mask and the number of combs scanned (a Bonferroni factor)."""

    best: np.ndarray
    log_p: np.ndarray
    shared: np.ndarray
    n_combs: int


def evaluate(evidence: CombScan, competitors: dict[str, str]) -> Evaluation:
    """Best comb of each family in each band; a family named in ``competitors`` loses the
    lines near its competitor's best comb, and every family the lines near shaft harmonics."""
    names = [f.name for f in evidence.families]
    shaft_bins = evidence.shaft_hz / evidence.step_hz
    near_shaft = np.abs(evidence.positions - shaft_bins * np.rint(evidence.positions / shaft_bins))
    shared = np.broadcast_to(near_shaft <= SHARED_BINS, evidence.log_p.shape).copy()
    best_plain, _ = evidence.best_combs(evidence.valid[:, None, :] & ~shared)
    ends = [*evidence.starts[1:], len(evidence.lines)]
    for name, rival in competitors.items():
        f, r = names.index(name), names.index(rival)
        cols = slice(evidence.starts[f], ends[f])
        fundamental = evidence.families[r].fault_hz * evidence.relative[best_plain[:, r]]
        distance = _distance_to_comb(
            evidence.positions[:, cols], fundamental / evidence.step_hz, shaft_bins
        )
        shared[:, :, cols] |= distance <= SHARED_BINS
    best, log_p = evidence.best_combs(evidence.valid[:, None, :] & ~shared)
    return Evaluation(best=best, log_p=log_p, shared=shared, n_combs=evidence.relative.size)


def build_indicators(
    evidence: CombScan,
    evaluation: Evaluation,
    band: int,
    alpha: float,
    alpha_warning: float,
    n_tests: int,
) -> dict[str, Indicator]:
    """The indicators of candidate ``band``, thresholds corrected for ``n_tests`` and the
    combs scanned."""
    corrections = n_tests * evaluation.n_combs
    threshold = math.log10(corrections / alpha)
    warning = math.log10(corrections / alpha_warning)
    ends = [*evidence.starts[1:], len(evidence.lines)]
    out = {}
    for f, family in enumerate(evidence.families):
        c = int(evaluation.best[band, f])
        score = -float(evaluation.log_p[band, f]) / math.log(10)
        cols = np.arange(evidence.starts[f], ends[f])
        cols = cols[evidence.valid[band, cols]]
        rows = zip(
            [evidence.lines[j] for j in cols],
            evidence.nominal_hz[cols].tolist(),
            (evidence.found[band, c, cols] * evidence.step_hz).tolist(),
            evidence.ratio[band, c, cols].tolist(),
            np.exp(evidence.line_log_p[band, c, cols]).tolist(),
            evaluation.shared[band, c, cols].tolist(),
            strict=True,
        )
        peaks = tuple(
            HarmonicPeak(line[1], line[2], nominal, found, ratio, p, shared)
            for line, nominal, found, ratio, p, shared in rows
        )
        out[family.name] = Indicator(
            name=family.name,
            frequency_hz=family.fault_hz,
            fundamental_hz=family.fault_hz * float(evidence.relative[c]),
            score=score,
            threshold=threshold,
            warning_threshold=warning,
            margin=score / threshold,
            exceeded=score > threshold,
            p_value=min(1.0, corrections * 10.0**-score),
            peaks=peaks,
        )
    return out
