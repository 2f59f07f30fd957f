"""The ``[aero]`` table of a case file -> ``AeroOptions`` (docs/cases.md)."""
from __future__ import annotations

from dataclasses import dataclass

from aero.indicial import PRESSURES
from aero.rational import FITS

from .validate import Table


#: Aerodynamic models: the 3-D indicial solver, or the 2-D typical section with the phi(t)
#: approximation (generalized Theodorsen function, k = 1, T = 4 by default) or exact Theodorsen.
AERO_MODELS = ("indicial", "typical_section_phi", "typical_section_theodorsen")
TWO_D_MODELS = ("typical_section_phi", "typical_section_theodorsen")
#: Which A(p) a 3-D flutter analysis uses (docs/cases.md, docs/rfa.md, docs/validation.md):
#: "phi_frequency" Eq. 34 with its constants and T fitted to the oscillating solver's A(ik)
#: (default: the most accurate lag-free model), "phi" Eq. 34 from the indicial coefficients of
#: ``pressure``, or a fit of ``aero.rational.FITS`` whose spec says ``transfer`` fitted to the
#: oscillating solver with 4 lags ("roger", "minimum_state": it adds aerodynamic-lag roots).
DEFAULT_TRANSFER = "phi_frequency"
#: ``[aero] T = "correlation"``: T of ``aero.correlation.load_correlation`` at the planform's
#: aspect ratio and taper (``resolve_correlation_T``; docs/cases.md, docs/validation.md §12).
CORRELATION = "correlation"


#: ``aero.transfer = "tabulated"``: the oscillating solver's own A(ik), splined in k
#: (``aero.rational.TabulatedSource``), for the k and p-k methods only; the default of a
#: compressible case (``flight.mach`` > 0 or ``flight.matched_point``, docs/validation.md §13).
TABULATED = "tabulated"
#: Flutter methods that take A(ik) on the imaginary axis only (the others need A(p) off it).
AXIS_METHODS = ("k", "pk")


def transfers() -> tuple:
    """The choices of ``aero.transfer`` (read from the live fit registry): the default, "phi",
    "tabulated", then every fit whose spec says ``transfer``."""
    fits = FITS.names(transfer=True)
    return tuple(dict.fromkeys((DEFAULT_TRANSFER, "phi", TABULATED, *fits)))


@dataclass(frozen=True)
class AeroOptions:
    """Options of the aerodynamic analysis.

    symmetry : +1 symmetric or -1 antisymmetric motion about the root (Eq. 21).
    phi_exponent : k of phi(t) = 1/(1 + t/T)^k (3 for finite wings, 1 in 2-D).
    model : one of AERO_MODELS.
    T : characteristic time [L/U] overriding the indicial fit (None: the fit; 4 for
        ``typical_section_phi`` unless given); with ``T_source`` = "correlation" the value of
        ``aero.correlation`` at the case's planform (``resolve_correlation_T``).
    pressure : pressure scheme of the indicial solver, a key of ``aero.indicial.PRESSURES``
        ("stark": Eqs. 24-26, reproduces Stark's tables; "continuous": second order in time,
        consistent with the oscillating solver).
    transfer : which A(p) the flutter analysis of a 3-D case uses, one of ``transfers()`` (None for
        the 2-D models, whose A(p) is ``model``).
    T_source : where T comes from: "fit" (T None: fitted by the analysis), "given" (a number in
        the file), "default" (4 of ``typical_section_phi``) or "correlation"
        (``[aero] T = "correlation"``).
    """

    symmetry: int = 1
    phi_exponent: int = 3
    model: str = "indicial"
    T: float | None = None
    pressure: str = "stark"
    transfer: str | None = "phi_frequency"
    T_source: str = "fit"


def parse_aero(t: Table) -> AeroOptions:
    symmetry = t.integer("symmetry", 1)
    if symmetry not in (1, -1):
        raise t.error("symmetry", f"must be 1 (symmetric) or -1 (antisymmetric), got {symmetry}")
    model = t.string("model", "indicial", choices=AERO_MODELS)
    for key in ("T", "phi_exponent"):
        if model == "typical_section_theodorsen" and t.has(key):
            raise t.error(key, "is not used by `aero.model` = 'typical_section_theodorsen'")
    if model in TWO_D_MODELS and t.has("pressure"):
        raise t.error("pressure", f"is a setting of the 3-D indicial solver, not of `aero.model` = {model!r}")
    correlation = t.has("T") and isinstance(t.data["T"], str)
    if correlation:
        if t.string("T") != CORRELATION:
            raise t.error("T", f"must be a number > 0 or {CORRELATION!r}, got {t.data['T']!r}")
        if model in TWO_D_MODELS:
            raise t.error("T", f"= {CORRELATION!r} is a correlation of the 3-D indicial solver's T, not for "
                               f"`aero.model` = {model!r}")
        T = None
    else:
        T = t.number("T", 4.0 if model == "typical_section_phi" else None, low=0, low_open=True)
    k = t.integer("phi_exponent", 1 if model in TWO_D_MODELS else 3, low=1)
    pressure = t.string("pressure", "stark", choices=tuple(PRESSURES))
    if model in TWO_D_MODELS and t.has("transfer"):
        raise t.error("transfer", f"is a setting of the 3-D models, not of `aero.model` = {model!r}")
    transfer = t.string("transfer", None if model in TWO_D_MODELS else DEFAULT_TRANSFER, choices=transfers())
    if correlation:
        _check_correlation_settings(t, symmetry, k, pressure, transfer)
    source = CORRELATION if correlation else "given" if t.has("T") else "fit" if T is None else "default"
    opts = AeroOptions(symmetry=symmetry, phi_exponent=k, model=model, T=T, pressure=pressure, transfer=transfer,
                       T_source=source)
    t.finish()
    return opts


def _check_correlation_settings(t: Table, symmetry: int, k: int, pressure: str, transfer: str) -> None:
    """``T = "correlation"`` only with the settings the correlation was built for (the shipped
    data file's ``built_for``) and the A(p) that uses the indicial T (``transfer = "phi"``)."""
    from aero.correlation import correlation_data

    built = correlation_data()["built_for"]
    rule = f"= {CORRELATION!r}"
    if transfer != "phi":
        raise t.error("T", f"{rule} is the T of the indicial phi model: it needs `aero.transfer` = 'phi' "
                           f"(got {transfer!r}, which fits its own T to the oscillating solver)")
    if k != built["phi_exponent"]:
        raise t.error("T", f"{rule} was built for `aero.phi_exponent` = {built['phi_exponent']}, got {k}")
    if symmetry != built["symmetry"]:
        raise t.error("T", f"{rule} was built for `aero.symmetry` = {built['symmetry']} (symmetric motion), "
                           f"got {symmetry}")
    if pressure not in correlation_data()["correlations"]:
        raise t.error("T", f"{rule} has no correlation for `aero.pressure` = {pressure!r}")


def resolve_correlation_T(aero: AeroOptions, planform, modes, file: str, grid=None, surfaces=()) -> AeroOptions:
    """``aero`` with T of the shipped correlations for the case when ``T_source`` is "correlation",
    else ``aero`` itself.

    T is that of the case's planform (A, taper), its grid (``grid``: i_s, j_s, rule) and its mode
    set (``aero.correlation.correlation_T``): the wing's modes must be the correlation's
    (``aero.correlation.CORRELATION_MODES``: modes 1-4 of Stark's Eq. 27 given as ``[[modes]]``,
    any names and order, each up to a constant factor), and modes on a control surface either
    none (the surface does not enter T) or the plunge h = 1 and the rotation h = x - x_h of one
    trailing-edge flap (``aero.correlation.flap_modes``), which the flap correction adds.

    Raises
    ------
    CaseError
        One line naming the file, ``aero.T`` and the rule broken.
    """
    from dataclasses import replace

    from aero.correlation import CORRELATION_MODES, correlation_T, flap_modes

    from .validate import CaseError

    if aero.T_source != CORRELATION:
        return aero
    rule = f"`aero.T` = {CORRELATION!r}"
    if not modes:
        raise CaseError(file, f"{rule} was built for the modes 1-4 of Stark's Eq. 27 given as [[modes]]; "
                              f"this case takes its modes from [structure]")
    wing = [m for m in modes if m.region == "wing"]
    matched = [_matching(m, CORRELATION_MODES) for m in wing]
    if None in matched or sorted(matched) != list(range(len(CORRELATION_MODES))):
        names = ", ".join(m.name for m in CORRELATION_MODES)
        raise CaseError(file, f"{rule} was built for the wing modes {names} of Stark's Eq. 27 (h = 1, g(eta), x, "
                              f"x g(eta), g = 1.2 eta^2 - 0.2 eta^4), each once; the case's wing modes "
                              f"({', '.join(m.name for m in wing) or 'none'}) differ")
    regions = sorted({m.region for m in modes if m.region != "wing"})
    flap = None
    if regions:
        (flap,) = [s for s in surfaces if s.name == regions[0]] or (None,)
        on = [m for m in modes if m.region == regions[0]]
        found = [_matching(m, flap_modes(flap.x_hinge, flap.name)) for m in on] if flap else [None]
        if len(regions) > 1 or None in found or sorted(found) != [0, 1]:
            raise CaseError(file, f"{rule} knows control-surface modes only as one trailing-edge flap's plunge "
                                  f"(h = 1) and rotation (h = x - x_h, `x_shift` = x_hinge), both, each once; the "
                                  f"case's modes on {', '.join(regions)} "
                                  f"({', '.join(m.name for m in modes if m.region != 'wing')}) differ")
    g = grid
    try:
        T, _ = correlation_T(aero.pressure, planform.aspect_ratio, planform.taper,
                             *((g.i_s, g.j_s, g.rule) if g is not None else ()), flap=flap)
    except ValueError as exc:
        raise CaseError(file, f"{rule} {exc}") from None
    return replace(aero, T=float(T))


def _matching(mode, reference) -> int | None:
    """Index of the reference polynomial mode that ``mode`` equals up to a constant factor (same
    region, same ``x_shift`` unless both are constant), or None."""
    from aero.modes import PolynomialMode

    if not isinstance(mode, PolynomialMode):
        return None
    own = {(int(a), int(b)): float(c) for a, b, c in mode.terms if c != 0}
    for i, ref in enumerate(reference):
        target = {(a, b): c for a, b, c in ref.terms}
        constant = set(target) == {(0, 0)}
        if mode.region != ref.region or (not constant and abs(mode.x_shift - ref.x_shift) > 1e-12):
            continue
        if own.keys() == target.keys():
            ratios = [own[key] / target[key] for key in target]
            if all(abs(r - ratios[0]) <= 1e-9 * abs(ratios[0]) for r in ratios):
                return i
    return None
