"""``tasrobot d2c``: discrete-to-continuous conversion of any discrete model (§4.6, App. C, §5.6).

    tasrobot d2c --num B... --den A... --dt T [--method zoh|tustin|matched]
                 [--integrator [--integrator-tol E]] [--json]

``--num``/``--den`` are the coefficients of G(z) in descending powers of z (as
python-control). ``--method zoh`` (the default, the thesis's §4.6) is the matrix
logarithm of :func:`identification.d2c.d2c`; where G(z) has a pole on the negative real
axis (eq. 5.6-1 has one) no real ZOH pre-image of its order exists, and the order is
raised by one per such pole, as MATLAB's ``d2c`` does
(:func:`identification.d2c_methods.d2c_zoh`). ``--method tustin`` inverts the bilinear
transformation the thesis used for its compensators (§5.6), ``--method matched`` maps
poles and zeros by s = ln(z)/T with the DC gain kept. ``--integrator`` takes the real
pole nearest z = 1 as exactly 1, and refuses (exit 2) when that pole is farther than
``--integrator-tol`` (default 0.02) from z = 1 or is not real: a pole that far is not a
drifting integrator but a real dynamic (a stable pole at z = 0.98 is a time constant of
1 s at T = 0.02 s, slower than any of the joints' T3, T4) or an unstable one (z = 2),
and snapping it would invent an integrator the data does not show. When the result has a
pole at s = 0 and is third order, the thesis's form k(b2 s² + b1 s + 1)/(s(T3 s + 1)(T4
s + 1)) (eq. 5.1-1) is printed as well.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from tasrobot.commands.options import add_json
from tasrobot.output import print_json

if TYPE_CHECKING:
    import numpy as np

__all__ = ["HELP", "add_arguments", "run", "INTEGRATOR_TOL"]

#: Default tolerance of ``--integrator``: the pole to snap must be within this of z = 1.
INTEGRATOR_TOL = 0.02


#: The command's line in ``tasrobot --help``.
HELP = "convert a discrete model to continuous time: ZOH, Tustin or matched"


def add_arguments(p) -> None:
    p.add_argument("--num", type=float, nargs="+", required=True, help="numerator of G(z)")
    p.add_argument("--den", type=float, nargs="+", required=True, help="denominator of G(z)")
    p.add_argument("--dt", type=float, required=True, help="sampling interval T (s, > 0)")
    p.add_argument(
        "--method",
        default="zoh",
        metavar="M",
        help="zoh (order raised for negative real poles), tustin or matched",
    )
    p.add_argument(
        "--integrator", action="store_true", help="take the real pole nearest z = 1 as 1"
    )
    p.add_argument(
        "--integrator-tol",
        type=float,
        default=INTEGRATOR_TOL,
        metavar="E",
        help="largest |z - 1| of the pole --integrator may snap, 0 < E < 1",
    )
    add_json(p)


def _poly(coeffs: np.ndarray, var: str) -> str:
    n = len(coeffs) - 1
    terms = []
    for i, c in enumerate(coeffs):
        p = n - i
        unit = "" if p == 0 else (var if p == 1 else f"{var}^{p}")
        terms.append(f"{c:+.6g}{' ' + unit if unit else ''}")
    return " ".join(terms)


def run(args) -> int:
    import numpy as np

    from identification import d2c_methods as conv

    # --integrator and its tolerance
    snap = {"integrator": args.integrator, "integrator_tol": args.integrator_tol}
    res = conv.conversion(args.num, args.den, args.dt, method=args.method, **snap)
    if args.json:
        print_json(res.to_dict())
        return 0
    print(
        f"G(z) = ({_poly(np.asarray(args.num), 'z')}) / ({_poly(np.asarray(args.den), 'z')})"
        f", T = {args.dt:g} s"
    )
    print(f"G(s) = ({_poly(np.asarray(res.num), 's')}) / ({_poly(np.asarray(res.den), 's')})")
    print(f"method: {res.method}")
    if res.added_order:
        print(
            f"note: the order was raised by {res.added_order}: a pole of G(z) on the "
            "negative real axis has no real ZOH pre-image of its own order, so it became "
            "a complex pair on s = (ln|z| ± iπ)/T whose sampling cancels against one zero"
        )
    if res.thesis_form is not None:
        print(f"thesis form (eq. 5.1-1): {res.thesis_form}")
    return 0
