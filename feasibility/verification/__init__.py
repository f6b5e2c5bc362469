"""Verification of sets of initial states by closed-loop simulation (Theorem 2's claims, run by run).

Theorem 2 claims that from every initial state of Theorem 1's set
:math:`\\mathcal S(T;u^*)` the ABF controller keeps :math:`q`, :math:`\\dot q`
and :math:`u` in their boxes and :math:`\\lVert\\chi\\rVert < \\varpi`, and
brings the errors inside :math:`\\varpi/K_{p_{\\min}}`,
:math:`\\varpi(1 + K_{p_{\\max}}/K_{p_{\\min}})` and :math:`\\epsilon` by
:math:`T`, under every disturbance of norm up to :math:`\\bar d`. This package
tests those claims on any star-shaped set of initial states at rest.

Module map
----------
* :mod:`.runs` -- gains (:func:`make_gains`), Theorem 1's set from the
  toolkit's bounds (:func:`build_viable_set`), the set-point simulator, the
  reference's own demand (:func:`reference_demand`) and the step check
  (:func:`step_converged_batch`).
* :mod:`.sets` -- :class:`InitialSet`: Theorem 1's sets, balls of offsets,
  star-shaped sets; boundary and inside samples.
* :mod:`.margins` -- normalised margins of every claim per run (:data:`MARGINS`).
* :mod:`.disturbances` -- disturbances of norm at most :math:`\\bar d`.
* :mod:`.failures` -- one function per failure family, each a frozen
  :class:`FailureClass`.
* :mod:`.falsification` -- CMA-ES search for the smallest margin (:func:`falsify`).
* :mod:`.core` -- :class:`VerificationContext`, :func:`verify_set` (sample,
  simulate, summarise) and :func:`verify_viable_set`.
* :mod:`.validated` -- the largest ball (and star-shaped set) that
  simulation does not refute, with an empirical certificate.
* :mod:`.batches` -- where the batches run: in this process, or as
  campaigns on an executor with a result store (:class:`Campaigns`).

Everything here is simulation evidence with its run counts, not proof.
"""

from .batches import Campaigns, CampaignSimulator
from .core import CHECKS, VerificationContext, VerificationResult, verify_set, verify_viable_set
from .disturbances import d_bar_of_offset, dbar_models
from .failures import CAUSES, FailureClass
from .falsification import FalsificationResult, falsify
from .margins import MARGINS, RunMargins, run_margins
from .runs import ReferenceDemand, build_viable_set, make_gains, make_simulator, reference_demand, step_converged_batch
from .sets import InitialSet
from .validated import Certificate, ValidatedSet, certificate_bound, smallest_T_for_offset, star_radii, validated_set

__all__ = [
    "Campaigns", "CampaignSimulator", "CHECKS", "CAUSES", "MARGINS", "VerificationContext", "VerificationResult", "verify_set", "verify_viable_set",
    "d_bar_of_offset", "dbar_models", "FailureClass", "FalsificationResult", "falsify", "RunMargins", "run_margins",
    "ReferenceDemand", "build_viable_set", "make_gains", "make_simulator", "reference_demand",
    "step_converged_batch", "InitialSet", "Certificate", "ValidatedSet", "certificate_bound", "smallest_T_for_offset", "star_radii", "validated_set",
]
