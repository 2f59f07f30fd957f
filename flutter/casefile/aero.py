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


def transfers() -> tuple:
    """The choices of ``aero.transfer`` (read from the live fit registry): the default, "phi",
    then every fit whose spec says ``transfer``."""
    fits = FITS.names(transfer=True)
    return tuple(dict.fromkeys((DEFAULT_TRANSFER, "phi", *fits)))


@dataclass(frozen=True)
class AeroOptions:
    """Options of the aerodynamic analysis.

    symmetry : +1 symmetric or -1 antisymmetric motion about the root (Eq. 21).
    phi_exponent : k of phi(t) = 1/(1 + t/T)^k (3 for finite wings, 1 in 2-D).
    model : one of AERO_MODELS.
    T : characteristic time [L/U] overriding the indicial fit (None: the fit; 4 for
        ``typical_section_phi`` unless given).
    pressure : pressure scheme of the indicial solver, a key of ``aero.indicial.PRESSURES``
        ("stark": Eqs. 24-26, reproduces Stark's tables; "continuous": second order in time,
        consistent with the oscillating solver).
    transfer : which A(p) the flutter analysis of a 3-D case uses, one of ``transfers()`` (None for
        the 2-D models, whose A(p) is ``model``).
    """

    symmetry: int = 1
    phi_exponent: int = 3
    model: str = "indicial"
    T: float | None = None
    pressure: str = "stark"
    transfer: str | None = "phi_frequency"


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
    T = t.number("T", 4.0 if model == "typical_section_phi" else None, low=0, low_open=True)
    k = t.integer("phi_exponent", 1 if model in TWO_D_MODELS else 3, low=1)
    pressure = t.string("pressure", "stark", choices=tuple(PRESSURES))
    if model in TWO_D_MODELS and t.has("transfer"):
        raise t.error("transfer", f"is a setting of the 3-D models, not of `aero.model` = {model!r}")
    transfer = t.string("transfer", None if model in TWO_D_MODELS else DEFAULT_TRANSFER, choices=transfers())
    opts = AeroOptions(symmetry=symmetry, phi_exponent=k, model=model, T=T, pressure=pressure, transfer=transfer)
    t.finish()
    return opts
