"""``cgscale verify``: does a rule's exact-scaled twin reproduce the original system?

The campaign is run in mode ``exact`` (the whole system scaled by h: domain, particles,
loading, durations; paper Sec. 2, Eq. 5), at the requested scale factors plus h = 1 as the
reference, with :class:`~cgscale.dispatch.local.LocalCampaign` under
``OUT/<campaign>-verify/`` (resumable; records like any campaign, apart from the study).
Then, for every rule, seed and h != 1, the twin is compared with the h = 1 run of the same
seed in two ways.

(a) **Thermo, step by step.** Every thermo column over its own factor
lambda_q(h) (the quantity of each column is declared in :data:`THERMO_QUANTITIES`) against
the h = 1 value, within the *deterministic horizon*: the rows of the growth phase
(``phase == 1``, boundary rows dropped) up to step :data:`HORIZON_STEPS` of the h = 1 run
(``--horizon``). Beyond it, rounding differences grow exponentially: an exact twin of the
805-sphere smoke sample at h = 1.5 agreed to 1e-8-1e-7 up to step 2,500, 1e-6 at ~3,400 and
5e-4 at 4,400 (end of growth); a factor that is a power of 2 scales every float exactly and
agrees to the printed digits throughout. Exact scaling keeps the step count, so rows are
matched at equal ``Step``; a rule that changes the number of steps (a time step that does
not scale like time, as ``sakai_cgm``'s h^(3/2) or ``spa``'s 1) is matched at equal scaled
time instead, interpolating the h = 1 rows linearly. The deviation of a value is
``|x_h / lambda - x_1| / max(|x_1|, floor)``, ``floor`` the larger of the column's absolute
floor (for columns that are ~0: strain, the z drift) and :data:`RELATIVE_FLOOR` times the
column's largest h = 1 magnitude. Criterion: the largest deviation over every column and
row is at most :data:`THERMO_TOLERANCE` (1e-6, fixed). It does not depend on ``T``: an exact
twin agrees to rounding (the thermo output has 10 significant digits, ~5e-10), any rule
that breaks similarity or changes time step / Rayleigh time is off by far more than 1e-6.

(b) **The measure, statistically.** The template's ``verify.measure`` G (for the biaxial
tests the gradient of the average contact force against axial strain,
:func:`cgscale.stats.fit_measure` over ``analysis.strain_window``), over lambda_F(h), the
rule's factor of the measure's quantity:
``r = G_h / (lambda_F(h) G_1)`` per seed, their mean and standard error over seeds.
Criterion: ``|mean r - 1| <= T + 2 SE``. The slack: after the deterministic horizon the
chaotic granular dynamics amplify rounding differences (a factor h that is not a power of 2
makes every product round differently), so each seed's twin wanders off its original (ratios
0.95-1.16 were seen for 805 spheres) while staying the same system statistically. 2 SE is
the ~95 % band of the mean over seeds; with one seed there is no SE and no slack.

A run that fails (LIGGGHTS error, lost particles, a deck that cannot be rendered) is a
failure of that rule at that h, reported with its reason, never a crash.

The package: :mod:`~cgscale.verify.thermo` (a), :mod:`~cgscale.verify.analysis` (b and the
verdict), :mod:`~cgscale.verify.results`, :mod:`~cgscale.verify.campaign` (the whole run).
"""

from cgscale.verify.analysis import analyse, summarise
from cgscale.verify.campaign import (
    Verification,
    check_factors,
    check_tolerance,
    parse_factors,
    unrenderable,
    verification_spec,
)
from cgscale.verify.errors import (
    DEFAULT_TOLERANCE,
    GROWTH_PHASE,
    HORIZON_STEPS,
    RELATIVE_FLOOR,
    RESULT_FILE,
    SUFFIX,
    THERMO_TOLERANCE,
    VerifyError,
    VerifyInputError,
    is_reference,
)
from cgscale.verify.results import FactorSummary, PairResult, VerifyResult
from cgscale.verify.thermo import (
    Column,
    ThermoComparison,
    check_columns,
    column_factors,
    compare_thermo,
    growth_rows,
    thermo_columns,
)

__all__ = [
    "DEFAULT_TOLERANCE",
    "GROWTH_PHASE",
    "HORIZON_STEPS",
    "RELATIVE_FLOOR",
    "RESULT_FILE",
    "SUFFIX",
    "THERMO_TOLERANCE",
    "Column",
    "FactorSummary",
    "PairResult",
    "ThermoComparison",
    "Verification",
    "VerifyError",
    "VerifyInputError",
    "VerifyResult",
    "analyse",
    "check_columns",
    "check_factors",
    "check_tolerance",
    "column_factors",
    "compare_thermo",
    "growth_rows",
    "is_reference",
    "parse_factors",
    "summarise",
    "thermo_columns",
    "unrenderable",
    "verification_spec",
]
