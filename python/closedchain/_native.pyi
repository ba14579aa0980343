"""Type stubs of closedchain's native extension (the Rust crate ``cc-py``).

Shapes use N = ``Arm.dof`` (or ``ClosedChain.dof`` = Σ N_i), k = the number of arms of a chain
and p = N − 6(k−1). Every array argument accepts anything ``numpy.asarray(x,
dtype=numpy.float64)`` accepts (lists, integer arrays, C- or F-ordered or strided views); every
array returned is a fresh C-ordered float64 array. Equation numbers are those of the report
(Unseren, ORNL/TM-13429, 1997).
"""

import os
from typing import Any, Callable, Dict, List, Literal, Mapping, Optional, Sequence, Tuple, Union, final

import numpy as np
import numpy.typing as npt

__all__ = [
    "Arm",
    "ChainMatrices",
    "ClosedChain",
    "ClosedChainError",
    "Contact",
    "Controller",
    "Distribution",
    "DynamicsError",
    "DynamicsBatch",
    "DynamicsDerivatives",
    "DynamicsResult",
    "Gains",
    "MinimumJerk",
    "ModelError",
    "OptimalDistributionResult",
    "RigidObject",
    "Scenario",
    "SimulationError",
    "Simulator",
    "LOG_FIELDS",
    "SIGNALS",
    "SUMMARY_FIELDS",
    "__version__",
    "load_scenario",
    "load_scenario_string",
    "_simulate",
    "_simulate_many",
    "_summary_table",
]

__version__: str
SIGNALS: Tuple[str, ...]
"""The recorded signals' names, in order (``SimulationResult``'s arrays; one list, in the core)."""
SUMMARY_FIELDS: Tuple[str, ...]
"""The run summary's field names, in order (``SimulationResult.summary``'s keys; one list, in the core)."""
LOG_FIELDS: Tuple[Tuple[str, str, str, str, bool], ...]
"""The MCAP log's fields that hold a signal, ``(topic, key, signal, kind, optional)``, topic by
topic: the core's field tables the log is written from, which ``read_log`` reads back. ``kind``:
``number`` (T,), ``count`` (T,) integers, ``row`` (T, width), ``per_arm`` (T, k, 6) or
``quaternion`` (``{x, y, z, w}`` → (T, 4)); ``optional``: logs written before the field existed
lack it (read as NaN, 0 or an empty row)."""

_ArrayLike = npt.ArrayLike
_Vector = npt.NDArray[np.float64]
_Matrix = npt.NDArray[np.float64]

class ClosedChainError(Exception):
    """Base class of the errors closedchain raises (bad arguments raise ``ValueError``)."""

class ModelError(ClosedChainError):
    """A model cannot be built: malformed or unsupported URDF, a tip not below the base, an
    unknown locked joint, non-physical inertia, a massless movable leaf, ...

    The message names the file (or ``<string>``), the element and the reason, e.g.
    ``panda.urdf: link 'panda_link3' <inertial>: inertia is not positive semi-definite (...)``.
    """

class DynamicsError(ClosedChainError):
    """A closed-chain call has no physical answer at this state: D (eq. 43) is not positive
    definite, an arm is at a kinematic singularity (J_iw J_iwᵀ singular, or A D⁻¹ Aᵀ of eq. 50),
    or U = [A; B] (eq. 53) is singular. The message names the matrix and the failing pivot."""

class SimulationError(ClosedChainError):
    """A simulation stopped early: the state diverged (a joint rate over the limit, the grasp
    error over the limit, a non-finite value) or the dynamics could not be solved at a step
    (DESIGN §9). The message has the step, the simulated time and the reason, e.g.
    ``simulation diverged at step 12 (t = 0.012000 s): joint 3 rate 51.2 exceeds 50``.

    Raised by :meth:`Simulator.step` and by ``closedchain.simulate`` (then ``result`` holds the
    run up to that point, and its log, if any, is complete and readable).
    """

    step: Optional[int]
    """Control steps completed when the run stopped (None when the message does not say)."""
    time: Optional[float]
    """Simulated time, s, when the run stopped (None when the message does not say)."""
    reason: Optional[str]
    """What was out of range, or why the dynamics failed."""
    result: Optional[Any]
    """``closedchain.simulate`` only: the ``SimulationResult`` up to the stop."""

@final
class Arm:
    """One serial arm read from a URDF: base link → tip (tool) link, N movable joints.

    Body i is the child link of movable joint i with everything rigidly attached to it: fixed
    joints are merged into their parent body, and movable joints off the base → tip path
    (fingers, a second arm) or listed in ``locked_joints`` are locked and merged, as
    Pinocchio's reduced model does.

    Conventions: SI units; 6-vectors linear first (twist ``[v; ω]``, wrench ``[f; n]``); world
    axes; the tool point is the origin of the tip link. Poses are 4×4 homogeneous matrices
    ``X_W_F`` (frame F in the world: ``p_W = R p_F + t``).

    An Arm holds its model and one workspace; calls from several threads are serialised.

    Raises ``ValueError`` (message "q: expected length 7, got 6", "q: expected shape (7,),
    got (2, 7)", "q[3] is nan; every entry must be finite") for bad arguments.
    """

    @staticmethod
    def from_urdf(
        path: Union[str, "os.PathLike[str]"],
        tip_link: str,
        *,
        base_link: Optional[str] = None,
        base_pose: Optional[_ArrayLike] = None,
        locked_joints: Optional[Mapping[str, float]] = None,
        inertia: str = "refuse",
    ) -> "Arm":
        """Reads the arm from ``base_link`` (default: the URDF root) to ``tip_link``.

        Args:
            path: the URDF file.
            tip_link: the tool link (any link below the base, e.g. a TCP behind fixed joints).
            base_link: the base link; ``None`` for the URDF root.
            base_pose: X_W_base, (4, 4), the pose of the base link in the world; rigid
                (rotation orthonormal to 1e-9 with det +1, last row ``[0, 0, 0, 1]``), else
                ``ValueError``. Default identity.
            locked_joints: joint name → value (rad or m). Path joints listed here are locked
                (removed from q); off-path movable joints not listed are locked at 0.
            inertia: what to do with a moving body (after merging) whose inertia no real body
                has (not positive semi-definite, or principal moments violating the triangle
                inequality): ``"refuse"`` (default: ``ModelError`` with the moments),
                ``"warn"`` (accept it as it is) or ``"fix"`` (replace it by the nearest
                physical inertia in the Frobenius norm: same principal axes, moments projected
                onto the physical cone). ``"warn"`` and ``"fix"`` issue a ``UserWarning`` and
                list it in :attr:`warnings`. Links that never move (a fixed base, links welded
                to it) are not checked.

        Raises:
            ModelError: the URDF cannot be read or the arm cannot be built.
            ValueError: ``base_pose`` or a locked value is malformed or not finite, or
                ``inertia`` is not one of the three policies.
        """

    @staticmethod
    def from_urdf_string(
        xml: str,
        tip_link: str,
        *,
        base_link: Optional[str] = None,
        base_pose: Optional[_ArrayLike] = None,
        locked_joints: Optional[Mapping[str, float]] = None,
        inertia: str = "refuse",
    ) -> "Arm":
        """Like :meth:`from_urdf`, from a URDF document in memory (messages say ``<string>``)."""

    @property
    def warnings(self) -> List[str]:
        """What was accepted or changed with a warning when the arm was read (an inertia
        under ``inertia="warn"`` or ``"fix"``); empty for a clean URDF."""
    @property
    def dof(self) -> int:
        """Number of movable joints N."""
    @property
    def joint_names(self) -> List[str]:
        """Names of the N movable joints, base to tip: the order of q, q̇, q̈ and τ."""
    @property
    def limits(self) -> Dict[str, _Vector]:
        """Joint limits, keys ``lower``, ``upper`` (rad or m), ``velocity`` (rad/s or m/s),
        ``effort`` (N·m or N), each (N,); ±inf where the URDF gives none (a continuous joint
        has no position limits)."""
    @property
    def name(self) -> str:
        """The robot name from the URDF."""
    @property
    def base_link(self) -> str:
        """The base link name."""
    @property
    def tip_link(self) -> str:
        """The tip (tool) link name."""
    @property
    def base_pose(self) -> _Matrix:
        """X_W_base, (4, 4): the pose of the base link in the world."""
    @property
    def gravity_vector(self) -> _Vector:
        """Gravity, (3,), m/s², world axes; default ``(0, 0, -9.81)``."""
    @property
    def total_mass(self) -> float:
        """Total mass of the moving bodies, kg."""

    def rnea(
        self,
        q: _ArrayLike,
        qd: _ArrayLike,
        qdd: _ArrayLike,
        f_tool: Optional[_ArrayLike] = None,
    ) -> _Vector:
        """Inverse dynamics, eq. (2) for one arm: τ = D(q) q̈ + C(q, q̇) + J_iwᵀ f_tool, (N,).

        Args:
            q, qd, qdd: joint positions, velocities, accelerations, each (N,).
            f_tool: (6,) wrench ``[f; n]`` the arm applies ON its environment at the tool
                point, world axes, moment about the tool point (the report's f_ci); the arm
                feels −f_tool. ``None`` for no contact.
        """
    def rnea_derivatives(
        self,
        q: _ArrayLike,
        qd: _ArrayLike,
        qdd: _ArrayLike,
        f_tool: Optional[_ArrayLike] = None,
    ) -> Tuple[_Matrix, _Matrix]:
        """Analytic derivatives of :meth:`rnea`: ``(dtau_dq, dtau_dqd)``, each (N, N), row i
        = τ_i, column k = q_k (q̇_k); ``∂τ/∂q̈`` is :meth:`crba`. ``f_tool`` as in :meth:`rnea`,
        held constant in world axes. Continuous joints are differentiated in their angle
        (Pinocchio's ``computeRNEADerivatives``)."""
    def tool_motion_derivatives(
        self, q: _ArrayLike, qd: _ArrayLike, qdd: _ArrayLike
    ) -> Tuple[_Matrix, _Matrix, _Matrix]:
        """``(dtwist_dq, dacc_dq, dacc_dqd)``, each (6, N): derivatives of the tool twist
        ``J q̇`` and of the classical tool acceleration ``J q̈ + J̇ q̇`` (world axes, tool point,
        linear rows first). ``∂(J q̇)/∂q̇`` and ``∂(J q̈ + J̇ q̇)/∂q̈`` are :meth:`jacobian`."""
    def nle(self, q: _ArrayLike, qd: _ArrayLike) -> _Vector:
        """Nonlinear effects C(q, q̇) = RNEA(q, q̇, 0): Coriolis, centripetal and gravity
        (eq. 2's C_i), (N,)."""
    def gravity(self, q: _ArrayLike) -> _Vector:
        """Gravity torques G(q) = RNEA(q, 0, 0) = ∂V/∂q, (N,)."""
    def gravity_torques(self, q: _ArrayLike) -> _Vector:
        """The same as :meth:`gravity` (cc-core's name, ``rnea::gravity_torques``)."""
    def rnea_batch(
        self, q: _ArrayLike, qd: _ArrayLike, qdd: _ArrayLike, *, workers: Optional[int] = None
    ) -> npt.NDArray[np.float64]:
        """:meth:`rnea` of B states (rows of q, qd, qdd, each (B, N); no tool wrench): τ (B, N),
        bit for bit a loop of single calls. GIL released; rows over ``workers`` threads (None:
        one per core)."""
    def crba_batch(self, q: _ArrayLike, *, workers: Optional[int] = None) -> npt.NDArray[np.float64]:
        """:meth:`crba` of B configurations: q (B, N) → D (B, N, N), bit for bit a loop of single
        calls. GIL released; rows over ``workers`` threads (None: one per core)."""
    def jacobian_batch(self, q: _ArrayLike, *, workers: Optional[int] = None) -> npt.NDArray[np.float64]:
        """:meth:`jacobian` of B configurations: q (B, N) → J (B, 6, N), bit for bit a loop of
        single calls. GIL released; rows over ``workers`` threads (None: one per core)."""
    def crba(self, q: _ArrayLike) -> _Matrix:
        """Joint-space inertia matrix D(q) of eq. (2), (N, N), symmetric positive definite."""
    def jacobian(self, q: _ArrayLike) -> _Matrix:
        """Tool Jacobian J_iw(q) of eq. (2) and (35), (6, N): linear rows first, world axes,
        at the tool point (Pinocchio's LOCAL_WORLD_ALIGNED): ``[v_tool; ω] = J q̇``."""
    def jdot_qdot(self, q: _ArrayLike, qd: _ArrayLike) -> _Vector:
        """J̇ q̇, (6,): ``[p̈_tool; ω̇]`` at q̈ = 0 without gravity, world axes — the classical
        acceleration of the tool point (enters eq. 40–46 through H_m)."""
    def tool_pose(self, q: _ArrayLike) -> _Matrix:
        """X_W_tool(q), (4, 4): the pose of the tool frame in the world."""
    def link_poses(self, q: _ArrayLike) -> Dict[str, _Matrix]:
        """X_W_link(q), (4, 4) each, for every link of the model (the base, the bodies, links
        merged through fixed or locked joints, the tool), keyed by link name."""
    def kinetic_energy(self, q: _ArrayLike, qd: _ArrayLike) -> float:
        """Kinetic energy T = ½ q̇ᵀ D(q) q̇, J."""
    def potential_energy(self, q: _ArrayLike) -> float:
        """Potential energy V = −Σ m_i gᵀ c_i of the moving bodies (zero at the world
        origin), J."""
    def __reduce__(self) -> Tuple[Any, Tuple[Any, ...]]:
        """Pickles as the URDF text, the tip and the options (base link, X_W_base, locked
        joints, gravity); a scenario's arms too. One whose URDF text is unknown raises
        ``TypeError``: pickle the :class:`Scenario` instead."""
    def __repr__(self) -> str: ...

_Psi = Literal["eq13", "eq21"]

@final
class RigidObject:
    """The rigid object the arms hold (eq. 4–6): mass m_c and inertia K_body about its CoM in
    object axes. The object frame has its origin at the CoM. Immutable.

    Raises ``ValueError`` for a wrong shape or NaN/inf, :class:`ModelError` for a mass ≤ 0 or
    a non-physical inertia.
    """

    def __new__(cls, mass: float, inertia: _ArrayLike, *, box_size: Optional[_ArrayLike] = None) -> "RigidObject":
        """Args:
        mass: m_c, kg, > 0.
        inertia: K_body, (3, 3), kg·m², about the CoM in object axes (symmetric, PSD,
            triangle inequalities).
        box_size: (3,), m, edge lengths of a display box centred on the CoM; optional.
        """
    @staticmethod
    def box(mass: float, size: _ArrayLike) -> "RigidObject":
        """A solid box of ``mass`` and edge lengths ``size`` (3,) centred on its CoM:
        K_body = m/12 · diag(y² + z², x² + z², x² + y²); ``box_size`` = ``size``."""
    @property
    def mass(self) -> float:
        """m_c, kg."""
    @property
    def inertia(self) -> _Matrix:
        """K_body, (3, 3), kg·m², about the CoM in object axes."""
    @property
    def box_size(self) -> Optional[_Vector]:
        """(3,), m, or None."""
    def __eq__(self, other: object, /) -> bool:
        """Same mass, inertia and box size."""
    def __reduce__(self) -> Tuple[Any, Tuple[float, _Matrix, Optional[_Vector]]]:
        """Pickles as (mass, inertia, box_size)."""
    def __repr__(self) -> str: ...

@final
class Distribution:
    """A load distribution (eq. 9–31 and the weighted family): the rule for Φ, the basis Ψ of
    null(L) — ``"eq13"``: Ψ = [−L_1⁻¹; L_2⁻¹] (k-arm form: one column block per arm after the
    first) or ``"eq21"``: Ψ = [−L_1⁻¹L_2; I] — and an optional constant nonsingular
    post-multiplier ``psi_post`` Q (6(k−1) square; Ψ ← ΨQ). The distribution changes ε = M f
    and conditioning only; q̈ and the true wrenches do not depend on it.

    A recipe: it is resolved when a :class:`ClosedChain` is built (Example 1 needs k; the
    non-squeezing split the object and, without shares, the grasp points). What can be checked
    earlier is checked at construction; every invalid choice raises ``ValueError`` with the
    core's reason (e.g. ``"distribution shares: must sum to 1 (eq. 25), sum is 0.9"``).
    """

    @staticmethod
    def example1(*, psi: _Psi = "eq21", psi_post: Optional[_ArrayLike] = None) -> "Distribution":
        """Example 1 (eq. 21–24): arm 1 carries everything, Φ = [L_1⁻¹; 0; …]; with the
        default Ψ of eq. (21), ε = [f_c2; …; f_ck]."""
    @staticmethod
    def example2(
        shares: _ArrayLike, *, psi: _Psi = "eq13", psi_post: Optional[_ArrayLike] = None
    ) -> "Distribution":
        """Example 2 (eq. 25–28) for k = len(shares) arms: Φ = [c_1 L_1⁻¹; …; c_k L_k⁻¹],
        Σ c_i = 1 (to 1e-9)."""
    @staticmethod
    def example3(*, psi: _Psi = "eq13", psi_post: Optional[_ArrayLike] = None) -> "Distribution":
        """Example 3 (eq. 29–31), Moore–Penrose: Φ = Lᵀ(LLᵀ)⁻¹, M = (ΨᵀΨ)⁻¹Ψᵀ, ΦᵀΨ = 0. It
        squeezes the object and depends on the length unit when the CoM is off the grasp
        centroid; the chain then lists a warning."""
    @staticmethod
    def moore_penrose(*, psi: _Psi = "eq13", psi_post: Optional[_ArrayLike] = None) -> "Distribution":
        """The same as :meth:`example3`."""
    @staticmethod
    def non_squeezing(
        shares: Optional[_ArrayLike] = None, *, psi: _Psi = "eq13", psi_post: Optional[_ArrayLike] = None
    ) -> "Distribution":
        """The consistent, non-squeezing split (Erhart & Hirche, IEEE T-RO 2015):
        Φ_W = W Lᵀ(L W Lᵀ)⁻¹, W = blockdiag(s_i m_c I₃, s_i R_o K_body R_oᵀ); unit-independent.

        Args:
            shares: load shares s (k,), each > 0, Σ s = 1. None: the shares that put the
                virtual grasp centroid Σ s_i p_i on the CoM (the lever rule), nearest to equal
                shares, computed from the grasps when the chain is built (the chain warns
                when the CoM cannot be reached, and fails when the CoM is outside the grasp
                points' hull).
        """
    @staticmethod
    def weighted(
        masses: _ArrayLike,
        inertias: Union[_ArrayLike, Sequence[_ArrayLike]],
        *,
        psi: _Psi = "eq13",
        psi_post: Optional[_ArrayLike] = None,
    ) -> "Distribution":
        """The weighted family Φ_W = W Lᵀ(L W Lᵀ)⁻¹, W = blockdiag(m_i I₃, R_o J_i R_oᵀ):
        virtual masses (k,) > 0, kg, and inertias (k, 3, 3) symmetric positive definite in
        object axes, kg·m²."""
    @staticmethod
    def beta(beta: _ArrayLike, psi: _Psi = "eq13", *, psi_post: Optional[_ArrayLike] = None) -> "Distribution":
        """The general family of eq. (19–20), M = βL + (ΨᵀΨ)⁻¹Ψᵀ, with a constant β of shape
        (6(k−1), 6); then Φ = L⁺ − Ψβ."""
    @property
    def kind(self) -> str:
        """The constructor: ``"example1"``, ``"example2"``, ``"example3"``,
        ``"moore_penrose"``, ``"non_squeezing"``, ``"weighted"`` or ``"beta"``."""
    @property
    def psi(self) -> str:
        """``"eq13"`` or ``"eq21"``."""
    @property
    def psi_post(self) -> Optional[_Matrix]:
        """Q, (6(k−1), 6(k−1)), or None."""
    @property
    def parameters(self) -> Dict[str, _Matrix]:
        """``{"shares"}`` (example2; non_squeezing with shares or once resolved by a chain),
        ``{"masses", "inertias"}`` (weighted), ``{"beta"}``, or ``{}``."""
    def __eq__(self, other: object, /) -> bool: ...
    def __reduce__(self) -> Tuple[Any, Tuple[Any, ...]]:
        """Pickles as its kind, Ψ, the post-multiplier and the rule's parameters; unpickling
        checks it as the constructor does."""
    def __repr__(self) -> str: ...

@final
class Contact:
    """A point contact of a grasp with Coulomb friction (issue 14): ``point`` and the unit
    ``normal`` (the direction of the push on the object) in the tool frame, the friction
    coefficient ``mu`` and bounds on the normal force (N). The force lies in the exact cone
    ‖f − (n·f)n‖ ≤ μ n·f.

    Raises:
        ValueError: a non-finite point, a non-unit normal, μ < 0, min_normal < 0 or
            max_normal < min_normal.
    """

    def __new__(
        cls,
        point: _ArrayLike,
        normal: _ArrayLike,
        mu: float,
        min_normal: float = 0.0,
        max_normal: Optional[float] = None,
    ) -> Contact: ...
    @property
    def point(self) -> _Vector:
        """Contact point, tool frame, (3,)."""
    @property
    def normal(self) -> _Vector:
        """Unit push direction, tool frame, (3,)."""
    @property
    def mu(self) -> float:
        """Friction coefficient μ."""
    @property
    def min_normal(self) -> float:
        """Smallest normal force (N)."""
    @property
    def max_normal(self) -> Optional[float]:
        """Largest normal force (N), or None."""
    def __repr__(self) -> str: ...

@final
class OptimalDistributionResult:
    """The optimal load distribution at one state (issue 14). Frozen; the arrays are
    read-only."""

    @property
    def status(self) -> str:
        """"optimal", or "infeasible" (then the least-violating answer: the smallest sum of
        violations, N and N·m, and among those the smallest cost)."""
    @property
    def wrenches(self) -> _Matrix:
        """f, (k, 6): row i is f_ci = [f; n] on the object at tool point i, world axes."""
    @property
    def eps(self) -> _Vector:
        """ε, (6(k−1),), of the chain's distribution (f = ΦY + Ψε, eq. 14)."""
    @property
    def tau(self) -> _Vector:
        """τ = blockdiag(D_i) q̈ + C + Jᵀ f, (N,)."""
    @property
    def Y(self) -> _Vector:
        """Y, (6,): the net wrench on the object at its CoM (eq. 5)."""
    @property
    def contact_forces(self) -> List[_Matrix]:
        """Per grasp, its contact forces on the object, (n_i, 3), world axes ((0, 3) if rigid)."""
    @property
    def active_constraints(self) -> List[str]:
        """The constraints that hold with equality (and, when infeasible, those violated), e.g.
        "torque_upper(joint=3)", "friction(grasp=0, contact=2)"."""
    @property
    def cost(self) -> float:
        """The cost at the answer."""
    @property
    def violation(self) -> float:
        """Sum of the violations (0 when optimal)."""
    @property
    def iterations(self) -> int:
        """Interior-point iterations (all phases)."""
    @property
    def solve_time(self) -> float:
        """Wall time of the core's solve, seconds."""
    def __repr__(self) -> str: ...

@final
class DynamicsResult:
    """Forward dynamics of a closed chain at one state (eq. 48–50, 14). Frozen; the arrays are
    read-only."""

    @property
    def qdd(self) -> _Vector:
        """q̈, (N,)."""
    @property
    def eps(self) -> _Vector:
        """ε, (6(k−1),), eq. (50): the internal-force vector of the chosen distribution
        (ε = M f, eq. 9)."""
    @property
    def wrenches(self) -> _Matrix:
        """f, (k, 6): row i is f_ci = [f; n], the wrench arm i applies ON the object at its tool
        point, world axes, moment about the tool point (the arm feels −f_ci). Independent of
        the distribution."""
    @property
    def motion_wrenches(self) -> _Matrix:
        """ΦY, (k, 6): the motion-inducing part of the wrenches (eq. 14)."""
    @property
    def internal_wrenches(self) -> _Matrix:
        """Ψε, (k, 6): the internal part (eq. 14); L·(Ψε) = 0."""
    @property
    def object_acceleration(self) -> _Vector:
        """[a_c; α], (6,): the classical acceleration of the CoM and the angular acceleration
        of the object, world axes."""
    @property
    def Y(self) -> _Vector:
        """Y = L f, (6,): the net wrench on the object at its CoM, world axes (eq. 4–5)."""
    @property
    def schur_condition(self) -> float:
        """A lower bound of cond(A D⁻¹ Aᵀ) (eq. 50) from its Cholesky factor; large near a
        kinematic singularity."""
    def __repr__(self) -> str: ...

@final
class DynamicsBatch:
    """Forward dynamics of B states (``ClosedChain.forward_dynamics_batch``): each field of
    :class:`DynamicsResult` with a leading axis of B, row b the result at state b. Frozen; the
    arrays are read-only."""

    @property
    def qdd(self) -> npt.NDArray[np.float64]:
        """q̈, (B, N)."""
    @property
    def eps(self) -> npt.NDArray[np.float64]:
        """ε, (B, 6(k−1))."""
    @property
    def wrenches(self) -> npt.NDArray[np.float64]:
        """f, (B, k, 6): the wrenches each arm applies on the object at its tool point."""
    @property
    def motion_wrenches(self) -> npt.NDArray[np.float64]:
        """ΦY, (B, k, 6)."""
    @property
    def internal_wrenches(self) -> npt.NDArray[np.float64]:
        """Ψε, (B, k, 6)."""
    @property
    def object_acceleration(self) -> npt.NDArray[np.float64]:
        """[a_c; α], (B, 6)."""
    @property
    def Y(self) -> npt.NDArray[np.float64]:
        """Y = L f, (B, 6)."""
    @property
    def schur_condition(self) -> npt.NDArray[np.float64]:
        """Lower bounds of cond(A D⁻¹ Aᵀ), (B,)."""
    def __len__(self) -> int: ...
    def __repr__(self) -> str: ...

@final
class DynamicsDerivatives:
    """Forward dynamics of a closed chain at one state (eq. 48) and its analytic derivatives.
    Columns are the coordinates q_k, q̇_k or τ_k (arm order); the ``dwrenches_*`` rows stack
    the k wrenches f_ci = [f; n] (6k). Frozen; the arrays are read-only."""

    @property
    def qdd(self) -> _Vector:
        """q̈, (N,)."""
    @property
    def eps(self) -> _Vector:
        """ε, (6(k−1),)."""
    @property
    def wrenches(self) -> _Matrix:
        """f, (k, 6): f_ci on the object at tool point i, world axes."""
    @property
    def dqdd_dq(self) -> _Matrix:
        """∂q̈/∂q, (N, N)."""
    @property
    def dqdd_dqd(self) -> _Matrix:
        """∂q̈/∂q̇, (N, N)."""
    @property
    def dqdd_dtau(self) -> _Matrix:
        """∂q̈/∂τ = D⁻¹Δ, (N, N) (eq. 49, 51)."""
    @property
    def deps_dq(self) -> _Matrix:
        """∂ε/∂q, (6(k−1), N)."""
    @property
    def deps_dqd(self) -> _Matrix:
        """∂ε/∂q̇, (6(k−1), N)."""
    @property
    def deps_dtau(self) -> _Matrix:
        """∂ε/∂τ, (6(k−1), N)."""
    @property
    def dwrenches_dq(self) -> _Matrix:
        """∂f/∂q, (6k, N)."""
    @property
    def dwrenches_dqd(self) -> _Matrix:
        """∂f/∂q̇, (6k, N)."""
    @property
    def dwrenches_dtau(self) -> _Matrix:
        """∂f/∂τ, (6k, N)."""
    def __repr__(self) -> str: ...

@final
class ChainMatrices:
    """The matrices of a closed chain at one state (q, q̇), by the report's names; world axes;
    frozen, read-only arrays. The reduced-order entries (B … reduced_mass) are None when
    ``matrices(..., reduced=False)``."""

    @property
    def L(self) -> _Matrix:
        """L = [L_1 … L_k], (6, 6k), eq. (7–8): wrenches at the tool points → the net wrench at
        the CoM; L_i = [[I, 0], [E_i, I]], E_i = −[ʷr_i]×."""
    @property
    def L_dot(self) -> _Matrix:
        """L̇, (6, 6k)."""
    @property
    def Phi(self) -> _Matrix:
        """Φ, (6k, 6): the load distribution, L Φ = I (eq. 11–12)."""
    @property
    def Phi_dot(self) -> _Matrix:
        """Φ̇, (6k, 6)."""
    @property
    def Psi(self) -> _Matrix:
        """Ψ, (6k, 6(k−1)): basis of null(L), eq. (13) or (21), times psi_post."""
    @property
    def Psi_dot(self) -> _Matrix:
        """Ψ̇, (6k, 6(k−1))."""
    @property
    def M(self) -> _Matrix:
        """M, (6(k−1), 6k): ε = M f (eq. 9); the unique M with [L; M]⁻¹ = [Φ Ψ]."""
    @property
    def S(self) -> _Matrix:
        """S = [L; M], (6k, 6k), eq. (10); S⁻¹ = [Φ Ψ] (eq. 11–12)."""
    @property
    def J(self) -> _Matrix:
        """J = blockdiag(J_1w, …, J_kw), (6k, N), eq. (36): tool Jacobians, world axes."""
    @property
    def J_qdot(self) -> _Vector:
        """J q̇, (6k,): the tool twists [v_i; ω_i]."""
    @property
    def Jdot_qdot(self) -> _Vector:
        """J̇ q̇, (6k,): the tools' classical acceleration at q̈ = 0."""
    @property
    def Lambda(self) -> _Matrix:
        """Λ = blockdiag(m_c I₃, K_c), (6, 6), eq. (5)."""
    @property
    def K_c(self) -> _Matrix:
        """K_c = R_o K_body R_oᵀ, (3, 3): the object's inertia about its CoM, world axes."""
    @property
    def D(self) -> _Matrix:
        """D = blockdiag(D_i) + JᵀΦΛΦᵀJ, (N, N), eq. (43)."""
    @property
    def C(self) -> _Vector:
        """C, (N,), eq. (44): the arms' C_i = RNEA(q, q̇, 0), gravity included."""
    @property
    def Hm_qdot(self) -> _Vector:
        """H_m q̇ = JᵀΦΛ(ΦᵀJ̇q̇ + Φ̇ᵀJq̇), (N,), eq. (45)."""
    @property
    def Hv(self) -> _Vector:
        """H_v = JᵀΦ[−m_c g; ω_c × K_c ω_c], (N,), eq. (46)."""
    @property
    def A(self) -> _Matrix:
        """A = ΨᵀJ, (6(k−1), N), eq. (38): the rigid-grasp constraints A q̇ = 0."""
    @property
    def Adot_qdot(self) -> _Vector:
        """Ȧ q̇ = Ψ̇ᵀJq̇ + ΨᵀJ̇q̇, (6(k−1),), eq. (47)."""
    @property
    def object_pose(self) -> _Matrix:
        """X_W_obj, (4, 4) = X_W_tool1 · X_tool1_obj."""
    @property
    def object_twist(self) -> _Vector:
        """[v_c; ω_c] = ΦᵀJq̇, (6,), eq. (36): the velocity of the CoM and the angular velocity."""
    @property
    def B(self) -> Optional[_Matrix]:
        """B, (p, N), eq. (52): ν = B q̇; rows ΦᵀJ (the object twist), then N_iᵀ per redundant
        arm (N_i an orthonormal basis of null(J_iw), picked at this state)."""
    @property
    def Bdot_qdot(self) -> Optional[_Vector]:
        """Ḃ q̇, (p,), with Ṅ_i = −J_iw⁺ J̇_iw N_i."""
    @property
    def Gamma(self) -> Optional[_Matrix]:
        """Γ, (N, p), eq. (54): [A; B]⁻¹ = [Υ Γ]; spans null(A), q̇ = Γν; here [J⁺Lᵀ, N]."""
    @property
    def Upsilon(self) -> Optional[_Matrix]:
        """Υ, (N, 6(k−1)), eq. (54); here J⁺Mᵀ."""
    @property
    def nu(self) -> Optional[_Vector]:
        """ν = B q̇, (p,): [object twist; self-motion]."""
    @property
    def reduced_mass(self) -> Optional[_Matrix]:
        """ΓᵀDΓ, (p, p), eq. (64): positive definite."""
    def as_dict(self) -> Dict[str, _Matrix]:
        """Every matrix by name (the reduced-order ones only when computed); the same arrays."""
    def __repr__(self) -> str: ...

@final
class ClosedChain:
    """k ≥ 2 arms rigidly holding one object (report §2–6), immutable.

    q, q̇, τ are the arms' vectors concatenated in arm order, length N = Σ N_i (``offsets``
    gives each arm's first index). Wrench sets are (k, 6) arrays (row i = [f; n] of grasp i;
    the flat (6k,) form is accepted too). Calls from several threads are serialised; the GIL
    is released while the core computes (``forward_dynamics``, a few microseconds, keeps it
    unless another thread's call holds the chain).

    Raises ``ValueError`` for malformed arguments (with expected and got), a distribution that
    does not fit the chain, or a bad grasp index; :class:`ModelError` when the core rejects the
    chain (an arm with fewer than 6 joints) or an assembly is unreachable;
    :class:`DynamicsError` at a singular state.
    """

    def __new__(
        cls,
        arms: Sequence[Arm],
        obj: RigidObject,
        grasps: Sequence[_ArrayLike],
        gravity: Optional[_ArrayLike] = None,
        distribution: Optional[Distribution] = None,
    ) -> "ClosedChain":
        """Args:
        arms: k ≥ 2 arms; their models are copied and their gravity replaced by ``gravity``.
        obj: the held object.
        grasps: k poses X_tool_i_obj, (4, 4) each and rigid: the object frame (at its CoM) in
            arm i's tool frame. The rigid grasp is X_W_tool1 · X_tool1_obj = X_W_tool_i ·
            X_tool_i_obj.
        gravity: (3,), m/s², world axes; None: (0, 0, −9.81).
        distribution: None: ``Distribution.example3()`` (Moore–Penrose).
        """
    def with_distribution(self, distribution: Distribution) -> "ClosedChain":
        """The same chain with another load distribution."""
    @property
    def k(self) -> int:
        """Number of arms."""
    @property
    def dof(self) -> int:
        """N = Σ N_i (the report's N₁₂ for k = 2)."""
    @property
    def constraint_dim(self) -> int:
        """6(k−1): the number of rigid-grasp constraints and the length of ε."""
    @property
    def offsets(self) -> List[int]:
        """Index of each arm's first joint in q."""
    @property
    def arms(self) -> List[Arm]:
        """Copies of the arms, with the chain's gravity."""
    @property
    def object(self) -> RigidObject:
        """The held object."""
    @property
    def grasps(self) -> List[_Matrix]:
        """X_tool_i_obj, (4, 4) each."""
    @property
    def gravity(self) -> _Vector:
        """(3,), m/s², world axes."""
    @property
    def distribution(self) -> Distribution:
        """The load distribution, resolved for this chain (non-squeezing shares filled in)."""
    @property
    def warnings(self) -> List[str]:
        """Warnings about the model: Moore–Penrose with the CoM off the grasp centroid (it
        squeezes and depends on the length unit); non-squeezing shares that cannot put the
        virtual centroid on the CoM."""

    def forward_dynamics_batch(
        self, q: _ArrayLike, qd: _ArrayLike, tau: _ArrayLike, *, workers: Optional[int] = None
    ) -> DynamicsBatch:
        """Forward dynamics of B states at once: row b of q, qd, tau, each (B, N), is one state;
        the result is bit for bit a loop of :meth:`forward_dynamics` calls. The GIL is released
        and the rows are spread over ``workers`` threads (None: one per core). A state with no
        answer raises its :class:`DynamicsError` prefixed with its row (``row 17: …``)."""
    def forward_dynamics_derivatives(self, q: _ArrayLike, qd: _ArrayLike, tau: _ArrayLike) -> "DynamicsDerivatives":
        """Forward dynamics (eq. 48) and its analytic derivatives with respect to q, q̇ and τ,
        by differentiating the structured solve (Cholesky of D, Schur complement). Examples 1–3
        and the β family (any Ψ and post-multiplier); ValueError for the weighted
        (non-squeezing) distribution."""
    def linearize(self, q: _ArrayLike, qd: _ArrayLike, tau: _ArrayLike) -> Tuple[_Matrix, _Matrix]:
        """``(A, B)`` of δẋ = A δx + B δτ for the state x = [q; q̇] at (q, q̇, τ):
        A = [[0, I], [∂q̈/∂q, ∂q̈/∂q̇]] (2N, 2N), B = [[0], [∂q̈/∂τ]] (2N, N)."""
    def forward_dynamics(self, q: _ArrayLike, qd: _ArrayLike, tau: _ArrayLike) -> DynamicsResult:
        """Forward dynamics, eq. (48), solved as eq. (49–50) through the Cholesky factor of D
        and the 6(k−1)-square Schur complement A D⁻¹ Aᵀ. ``qd`` should satisfy A q̇ = 0
        (:meth:`consistent_velocity`).

        Raises:
            ValueError: a wrong length or shape, or a NaN/inf.
            DynamicsError: D or A D⁻¹ Aᵀ is singular (an arm at a kinematic singularity).
        """
    def optimal_distribution(
        self,
        q: _ArrayLike,
        qd: _ArrayLike,
        qdd: _ArrayLike,
        *,
        cost: str = "torque",
        torque_weights: Optional[_ArrayLike] = None,
        torque_limits: Union[None, str, _ArrayLike] = None,
        contacts: Optional[Sequence[Optional[Sequence[Contact]]]] = None,
        wrench_length: float = 0.1,
        eps_ref: Optional[_ArrayLike] = None,
        eps_lower: Optional[_ArrayLike] = None,
        eps_upper: Optional[_ArrayLike] = None,
        max_force: Optional[float] = None,
        max_moment: Optional[float] = None,
    ) -> OptimalDistributionResult:
        """The optimal load distribution (issue 14) at (q, q̇) with joint accelerations q̈
        consistent with the grasps: ε (f = ΦY + Ψε, eq. 14) minimising ``cost`` — "torque"
        ½Σ w_j τ_j² (default w_j = 1/τ_max,j² where a limit is known), "wrench"
        ½Σ(‖f_i‖² + ‖n_i‖²/ℓ²) with ℓ = ``wrench_length``, or "internal" ½‖ε − ε_ref‖² — under
        |τ_j| ≤ ``torque_limits`` (None, "urdf" or N limits, inf for none), rigid-grasp bounds
        ``max_force``/``max_moment`` (norms), per-grasp point contacts (``contacts``: None for
        all rigid, or one entry per grasp, None or a list of :class:`Contact`) in their exact
        friction cones, and optional bounds on ε.

        Raises:
            ValueError: a wrong length, a NaN, an unknown cost, a bad contact.
        """
    def matrices(self, q: _ArrayLike, qd: _ArrayLike, *, reduced: bool = True) -> ChainMatrices:
        """Every matrix of the joint-space model (eq. 7–47) and, with ``reduced``, of the
        reduced-order model (eq. 52–64) with the built-in pseudovelocities, at (q, q̇).

        Raises:
            DynamicsError: ``reduced`` and an arm's J_iw has lost rank (pass reduced=False).
        """
    def delta(self, q: _ArrayLike, qd: Optional[_ArrayLike] = None) -> _Matrix:
        """Δ = I − Aᵀ(AD⁻¹Aᵀ)⁻¹AD⁻¹, (N, N), eq. (51): idempotent with rank N − 6(k−1).
        Depends on q only (``qd`` is checked and ignored)."""
    def assemble(
        self, object_pose: _ArrayLike, q0: Optional[_ArrayLike] = None, restarts: int = 20
    ) -> _Vector:
        """q, (N,), with every tool at its grasp for the object pose X_W_obj (4, 4), to
        1e-12 (m, rad): damped least squares per arm, from its part of ``q0`` when given, then
        from ``restarts`` seeded random guesses inside the joint limits (the solution farthest
        from limits and singularities is kept).

        Raises:
            ModelError: a grasp pose is unreachable; names the arm and the residual.
        """
    def consistent_velocity(self, q: _ArrayLike, qd0: _ArrayLike) -> _Vector:
        """(I − A⁺A) q̇0, (N,): the joint rates nearest ``qd0`` (Euclidean) with A q̇ = 0."""
    def split(self, q: _ArrayLike, wrenches: _ArrayLike) -> Tuple[_Matrix, _Matrix]:
        """(motion, internal), (k, 6) each: motion = Φ L f, internal = f − motion = Ψ M f by
        the chain's distribution at q (eq. 12, 14)."""
    def null_space_projection(self, q: _ArrayLike, wrenches: _ArrayLike) -> _Matrix:
        """(I − L⁺L) f, (k, 6): the internal part of a wrench set independent of the
        distribution (its orthogonal projection onto null(L))."""
    def squeeze_wrenches(self, q: _ArrayLike, s: float, i: int = 0, j: int = 1) -> _Matrix:
        """(k, 6): a squeeze of ``s`` newtons between grasps i and j at q — f_ci = s·u,
        f_cj = −s·u, u the unit vector from tool point i to tool point j, no moments, zero
        elsewhere. It lies in null(L); negative s is tension. Add Jᵀ times it to τ to command
        it."""
    def squeeze_of(self, q: _ArrayLike, wrenches: _ArrayLike, i: int = 0, j: int = 1) -> float:
        """The squeeze in a wrench set, N (positive pushes tools i and j together):
        s = ½ (f_ci − f_cj)·u."""
    def __reduce__(self) -> Tuple[Any, Tuple[List[Arm], RigidObject, List[_Matrix], _Vector, Distribution]]:
        """Pickles as its parts ``(arms, obj, grasps, gravity, distribution)``, the arms as
        their URDF text and options — a scenario's ``truth`` and ``controller_chain`` too. One
        with an arm whose URDF text is unknown raises ``TypeError``."""
    def __repr__(self) -> str: ...

_Integrator = Literal["rk4", "semi_implicit_euler"]
_Reference = Tuple[_Matrix, _Vector, _Vector]

@final
class Gains:
    """The gains of the controller's servo laws, per unit of mass-normalised acceleration (the
    controller cancels the dynamics, so they are ω² and 2ζω). Immutable, comparable, picklable.

    The object servo is ``a_d + K_d(ν_d − ν) + K_p [p_d − p; log(R_d Rᵀ)]`` (position and
    orientation gains separately); the self-motion servo ``−k_null Nᵀq̇ + k_posture Nᵀ(q_posture
    − q)``; the internal-force servo ``ε_d + kp_force (ε_d − ε_m) + ki_force ∫(ε_d − ε_m) dt``.
    Defaults: ω = 10 rad/s, ζ = 1, self-motion damping 10/s, no posture, no force feedback.
    """

    def __new__(
        cls,
        *,
        kp_position: float = 100.0,
        kd_position: float = 20.0,
        kp_orientation: float = 100.0,
        kd_orientation: float = 20.0,
        k_null: float = 10.0,
        k_posture: float = 0.0,
        kp_force: float = 0.0,
        ki_force: float = 0.0,
    ) -> "Gains":
        """Every gain finite and ≥ 0, else ``ValueError``."""
    @property
    def kp_position(self) -> float:
        """Position stiffness K_p, 1/s²."""
    @property
    def kd_position(self) -> float:
        """Position damping K_d, 1/s."""
    @property
    def kp_orientation(self) -> float:
        """Orientation stiffness, 1/s²."""
    @property
    def kd_orientation(self) -> float:
        """Orientation damping, 1/s."""
    @property
    def k_null(self) -> float:
        """Self-motion damping, 1/s (redundant arms)."""
    @property
    def k_posture(self) -> float:
        """Self-motion posture stiffness, 1/s² (0: none)."""
    @property
    def kp_force(self) -> float:
        """Proportional feedback on the measured ε (dimensionless; 0: open loop)."""
    @property
    def ki_force(self) -> float:
        """Integral feedback on the measured ε, 1/s (0: none)."""
    def as_dict(self) -> Dict[str, float]:
        """Every gain by name."""
    def replace(self, **changes: float) -> "Gains":
        """A copy with some gains changed, e.g. ``gains.replace(kp_force=0.5)``."""
    def __eq__(self, other: object, /) -> bool: ...
    def __reduce__(self) -> Tuple[Any, Tuple[()]]: ...
    def __repr__(self) -> str: ...

@final
class Controller:
    """The decoupled position / internal-force controller of the report (§7, eq. 66–69) over its
    own model of the chain (which may differ from the simulated truth).

    τ = τᵖ + τˢ, τᵖ = −(D[ΥȦ + ΓḂ] − H_m)Γν + C + H_v (eq. 66), τˢ = Aᵀτ_fˢ + DΓτ_pˢ (eq. 67).
    With a perfect model the closed loop is ν̇ = τ_pˢ (eq. 68: ν̇ = B q̈ + Ḃ q̇, the object's
    [a_c; α] then the self-motion) and ε = τ_fˢ (eq. 69). Steps allocate nothing in the core;
    calls from several threads are serialised; the GIL is released while it computes.
    """

    def __new__(
        cls,
        chain: ClosedChain,
        *,
        gains: Union[Gains, Mapping[str, float], None] = None,
        saturate: bool = False,
        posture: Optional[_ArrayLike] = None,
        integral_limit: float = 1000.0,
    ) -> "Controller":
        """Args:
        chain: the controller's model.
        gains: a :class:`Gains`, a dict of some gains by name (the rest default), or None.
        saturate: clamp τ to the URDF effort limits (otherwise only count violations).
        posture: q_posture, (N,), for the self-motion servo (``k_posture``); None: none.
        integral_limit: bound on each integral term of the force servo (anti-windup), ≥ 0.
        """
    def step(
        self,
        q: _ArrayLike,
        qd: _ArrayLike,
        pose: _ArrayLike,
        twist: Optional[_ArrayLike] = None,
        acceleration: Optional[_ArrayLike] = None,
        *,
        eps_d: Optional[_ArrayLike] = None,
        internal_wrenches: Optional[_ArrayLike] = None,
        measured_wrenches: Optional[_ArrayLike] = None,
        dt: float = 0.001,
        optimal: bool = False,
    ) -> _Vector:
        """One control step; returns τ, (N,).

        Args:
            q, qd: the state, (N,) each.
            pose: X_W_obj desired, (4, 4), rigid.
            twist: desired [v_c; ω], (6,), world axes; None: zero.
            acceleration: desired [v̇_c; ω̇], (6,); None: zero (feedforward a_d).
            eps_d: ε_d, (6(k−1),), in the controller's coordinates (ε = M f, eq. 9).
            internal_wrenches: or a desired internal wrench set f_d, (k, 6) (e.g.
                ``ClosedChain.squeeze_wrenches``), commanded as ε_d = M f_d at this state.
                Neither: ε_d = 0; both: ``ValueError``.
            measured_wrenches: the wrist-sensor wrenches f_m, (k, 6) (on the object, at the
                tool points), for the force PI; None: open loop (τ_fˢ = ε_d).
            dt: the control period, s, > 0 (for the integral).
            optimal: ε_d from the controller's optimal problem (a :meth:`Scenario.controller`
                of ``[internal_force] kind = "optimal"``), solved at the state and the joint
                acceleration the law commands, q̈_d = Γτ_pˢ − (ΥȦ + ΓḂ)q̇; an infeasible step
                keeps the previous ε_d (``optimal_infeasible_steps``). Not with ``eps_d`` or
                ``internal_wrenches``.

        Raises:
            ValueError: a wrong length or shape, a NaN/inf, a non-rigid pose.
            DynamicsError: the controller's model is singular at q, or ``optimal=True`` on a
                controller without an optimal problem.
        """
    def reset(self) -> None:
        """Clears the integral of the force servo and the null-space basis (a new run)."""
    @property
    def tau_p(self) -> Optional[_Vector]:
        """τ_pˢ of the last step, (p,), p = N − 6(k−1): the pseudo-acceleration command of
        eq. (68), [object [a; α]; self-motion]. Zero before the first step; None after a step
        that raised (as every value of the last step below: it has none)."""
    @property
    def tau_f(self) -> Optional[_Vector]:
        """τ_fˢ of the last step, (6(k−1),): the internal-force command of eq. (69)."""
    @property
    def optimal_infeasible_steps(self) -> int:
        """Steps with ``optimal=True`` whose program was infeasible (previous ε_d kept), since
        the controller was built or reset."""
    @property
    def eps_desired(self) -> Optional[_Vector]:
        """ε_d of the last step, (6(k−1),)."""
    @property
    def eps_measured(self) -> Optional[_Vector]:
        """ε_m = M f_m of the last step's measured wrenches, (6(k−1),); zero without them."""
    @property
    def pose_error(self) -> Optional[_Vector]:
        """[p_d − p; log(R_d Rᵀ)] of the last step, (6,), m and rad, world axes."""
    @property
    def limit_violations(self) -> Optional[int]:
        """Joints whose torque exceeded the URDF effort limit at the last step."""
    @property
    def max_effort_ratio(self) -> Optional[float]:
        """The largest |τ_i| / effort_i of the last step."""
    @property
    def gains(self) -> Gains:
        """The servo gains."""
    @property
    def saturate(self) -> bool:
        """Whether τ is clamped to the effort limits."""
    @property
    def posture(self) -> Optional[_Vector]:
        """q_posture, (N,), or None."""
    @property
    def integral_limit(self) -> float:
        """The anti-windup bound of the force integral."""
    @property
    def dof(self) -> int:
        """N."""
    @property
    def k(self) -> int:
        """Number of arms."""
    def __repr__(self) -> str: ...

@final
class Simulator:
    """The simulated closed chain (DESIGN §5): the truth model of eq. (48), fixed-step
    integration (RK4 or semi-implicit Euler) with substeps, Baumgarte stabilisation of the
    6(k−1)-D grasp error (A q̈ + Ȧ q̇ = −2ζω₀ A q̇ − ω₀² e), optional projection of q onto the
    grasp and of q̇ onto null(A) after each substep, energy bookkeeping, divergence detection.
    Calls from several threads are serialised; the GIL is released while it integrates.
    """

    def __new__(
        cls,
        chain: ClosedChain,
        q0: _ArrayLike,
        qd0: Optional[_ArrayLike] = None,
        *,
        dt: float = 0.001,
        substeps: int = 1,
        integrator: _Integrator = "rk4",
        baumgarte: Optional[Tuple[float, float]] = ...,
        project_q: bool = False,
        project_qd: bool = False,
        max_grasp_error_m: float = 0.01,
        max_grasp_error_rad: float = 0.1,
        max_joint_rate: float = 50.0,
    ) -> "Simulator":
        """Args:
        chain: the truth.
        q0: initial joint positions, (N,) (e.g. ``chain.assemble(X_W_obj)``).
        qd0: initial joint rates, (N,), with A q̇ = 0 (``chain.consistent_velocity``); None: 0.
        dt: the control period, s: one :meth:`step` advances this much.
        substeps: integration steps per control period, ≥ 1.
        integrator: ``"rk4"`` or ``"semi_implicit_euler"``.
        baumgarte: (ω₀ rad/s, ζ), default (20.0, 1.0); None: no stabilisation.
        project_q, project_qd: project after each substep (mass-weighted Gauss–Newton / onto
            null(A)).
        max_grasp_error_m, max_grasp_error_rad, max_joint_rate: the divergence limits (m, rad,
            rad/s or m/s); ``inf`` for none.

        Raises:
            ValueError: a wrong length, a NaN/inf, a bad setting.
        """
    def step(self, tau: _ArrayLike) -> None:
        """Advances ``dt`` with the joint torques τ (N,) held constant.

        Raises:
            SimulationError: the state diverged or the dynamics failed (``step``, ``time``,
                ``reason``).
        """
    def reset(self, q: _ArrayLike, qd: Optional[_ArrayLike] = None) -> None:
        """Restarts from (q, q̇), (N,) each (q̇ default zero), at t = 0: the step count, the work
        and the energy reference E(0) are reset."""
    def evaluate(self, tau: _ArrayLike) -> DynamicsResult:
        """Forward dynamics of the truth at the current state under τ (N,), stabilised as the
        integrator sees it (eq. 48–50, 14): q̈, ε and the true contact wrenches. q̈, the
        wrenches, Y and the object acceleration are physical; the motion / internal split is
        by the chain's own distribution (motion ΦY, internal f − ΦY: Ψε for any Ψ); ε is that
        of the simulator's truth (arm 1 carries, Ψ of eq. 13): ε_j = L_{j+1} f_{j+1}, arm
        j+1's wrench moved to the CoM."""
    @property
    def q(self) -> _Vector:
        """Joint positions, (N,)."""
    @property
    def qd(self) -> _Vector:
        """Joint rates, (N,)."""
    @property
    def time(self) -> float:
        """Simulated time, s."""
    @property
    def steps(self) -> int:
        """Control steps taken."""
    @property
    def energy(self) -> float:
        """E = T + V of the arms and the object at the current state, J."""
    @property
    def energy_balance(self) -> float:
        """E(t) − E(0) − ∫τᵀq̇ dt, J: zero for an exact integration without stabilisation."""
    @property
    def work(self) -> float:
        """∫τᵀq̇ dt so far, J."""
    @property
    def grasp_error(self) -> Tuple[float, float]:
        """(m, rad): the largest translation and rotation between the object pose implied by
        arm 1's grasp and by any other arm's."""
    @property
    def dof(self) -> int:
        """N."""
    @property
    def dt(self) -> float:
        """The control period, s."""
    @property
    def substeps(self) -> int:
        """Integration substeps per control period."""
    @property
    def integrator(self) -> str:
        """``"rk4"`` or ``"semi_implicit_euler"``."""
    @property
    def baumgarte(self) -> Optional[Tuple[float, float]]:
        """(ω₀ rad/s, ζ), or None."""
    def __repr__(self) -> str: ...

@final
class MinimumJerk:
    """A minimum-jerk (quintic) path of the object's CoM frame in SE(3) through waypoints
    (DESIGN §5). Between X_a and X_b over T s, s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, τ = t/T:
    p = p_a + s Δp, R = exp(s φ) R_a with φ = log(R_b R_aᵀ) (world axes), so ω = ṡφ, α = s̈φ.
    Velocity and acceleration are zero at every waypoint; after the last the pose is held.
    """

    def __new__(
        cls, start_pose: _ArrayLike, waypoints: Optional[Sequence[Tuple[_ArrayLike, float]]] = None
    ) -> "MinimumJerk":
        """Args:
        start_pose: X_W_obj at t = 0, (4, 4), rigid.
        waypoints: (X_W_obj (4, 4), seconds to reach it from the previous pose, > 0) pairs.
        """
    def sample(self, t: float) -> _Reference:
        """(X_W_obj (4, 4), twist [v; ω] (6,), acceleration [v̇; ω̇] (6,)) at ``t`` s, world
        axes, at the CoM — the arguments ``pose, twist, acceleration`` of
        :meth:`Controller.step`."""
    @property
    def duration(self) -> float:
        """Total duration, s."""
    @property
    def start_pose(self) -> _Matrix:
        """X_W_obj at t = 0, (4, 4)."""
    def __repr__(self) -> str: ...

@final
class Scenario:
    """A scenario (TOML, DESIGN §5), loaded and validated: arms, object, grasps, distribution,
    gains, internal-force reference, trajectory, simulation and log settings, and q0 assembled
    by IK. Immutable. Pickles as its text, base folder and label (unpickling loads it again).
    """

    def __new__(
        cls,
        text: str,
        base_dir: Union[str, "os.PathLike[str]", None] = ...,
        label: Optional[str] = None,
    ) -> "Scenario":
        """Parses ``text``; ``urdf = "…"`` paths are relative to ``base_dir`` (default ``"."``);
        None resolves them by file name against the models embedded in the package
        (``ur5.urdf``, ``panda.urdf``). ``label`` names it in messages (default ``<string>``).

        Raises:
            ModelError: naming the key and the reason (``arms[1].urdf: cannot read …``,
                ``simulation.integrator: 'x' is not rk4 or semi_implicit_euler``, …).
        """
    @property
    def name(self) -> str:
        """The scenario's ``name``."""
    @property
    def text(self) -> str:
        """The scenario text (TOML), as logged in the MCAP metadata."""
    @property
    def label(self) -> str:
        """Where it came from: the file path, ``<string>`` or ``<embedded default>``."""
    @property
    def base_dir(self) -> Optional[str]:
        """The absolute folder URDF paths are relative to, or None for the embedded models."""
    @property
    def truth(self) -> ClosedChain:
        """The simulated truth."""
    @property
    def controller_chain(self) -> ClosedChain:
        """The controller's model: the truth with ``[controller.model_error]`` applied."""
    @property
    def q0(self) -> _Vector:
        """The initial configuration, (N,), assembled by IK at ``start_pose``."""
    @property
    def start_pose(self) -> _Matrix:
        """X_W_obj at the start, (4, 4)."""
    @property
    def trajectory(self) -> MinimumJerk:
        """The object path."""
    @property
    def internal_force(self) -> Dict[str, Any]:
        """``{"eps": (6(k−1),)}``, ``{"squeeze": N, "between": (i, j)}`` (1-based grasps) or
        ``{"optimal": cost, "torque_limits": (N,) or None}`` (ε_d chosen at every control step by
        the optimal load distribution, ``[internal_force] kind = "optimal"``)."""
    @property
    def gains(self) -> Gains:
        """The servo gains."""
    @property
    def saturate(self) -> bool:
        """Whether the controller clamps τ to the effort limits."""
    @property
    def duration(self) -> float:
        """Simulated duration, s."""
    @property
    def dt(self) -> float:
        """Control period, s."""
    @property
    def substeps(self) -> int:
        """Integration substeps per control period."""
    @property
    def integrator(self) -> str:
        """``"rk4"`` or ``"semi_implicit_euler"``."""
    @property
    def baumgarte(self) -> Optional[Tuple[float, float]]:
        """(ω₀ rad/s, ζ), or None."""
    @property
    def log_rate(self) -> float:
        """Samples per second of ``simulate`` and of each topic of the log, Hz."""
    @property
    def urdfs(self) -> Dict[str, str]:
        """The URDFs used, file name → text (the log's attachments)."""
    def controller(self) -> Controller:
        """A controller set up as the scenario's (model, gains, saturation, posture q0, and the
        optimal problem of ``[internal_force] kind = "optimal"`` for ``step(..., optimal=True)``)."""
    def simulator(self) -> Simulator:
        """A simulator of the truth at (q0, 0) with the scenario's settings."""
    def __reduce__(self) -> Tuple[Any, Tuple[str, Optional[str], str]]: ...
    def __repr__(self) -> str: ...

def load_scenario(path: Union[str, "os.PathLike[str]", None] = None) -> Scenario:
    """Loads a scenario file (URDF paths relative to its folder); None: the embedded default
    (the UR5 and the Panda carrying a 3 kg box while squeezing it with 20 N).

    Raises:
        ModelError: the file cannot be read or is invalid; the message names the key.
    """

def load_scenario_string(text: str, base_dir: Union[str, "os.PathLike[str]", None] = ...) -> Scenario:
    """Parses a scenario from its TOML text, URDF paths relative to ``base_dir`` (default
    ``"."``; None: the embedded models by file name). The same as ``Scenario(text, base_dir)``."""

def _simulate(
    scenario: Scenario,
    duration: Optional[float] = None,
    log: Optional[str] = None,
    progress: Optional[Callable[[float], None]] = None,
) -> Tuple[
    Dict[str, npt.NDArray[Any]],
    Dict[str, Any],
    str,
    Optional[BaseException],
    Optional[Tuple[Optional[int], Optional[float], str]],
]:
    """The native half of ``closedchain.simulate``: (signals, summary, summary table, the
    exception that stopped the run from Python or None, and why the run stopped early as
    ``(step, time, reason)`` or None)."""

def _summary_table(summary: Mapping[str, Any]) -> str:
    """The core's summary table (what ``closedchain simulate`` prints) of a summary dict
    (``SimulationResult.summary``); a missing field reads ``n/a``, a ``source`` gets a row."""

def _simulate_many(
    scenarios: Sequence[Scenario],
    workers: Optional[int] = None,
    duration: Optional[float] = None,
    progress: Optional[Callable[[float], None]] = None,
) -> Tuple[List[Tuple[Dict[str, npt.NDArray[Any]], Dict[str, Any], str]], Optional[BaseException]]:
    """The native half of ``closedchain.simulate_many``: per scenario, in input order,
    (signals, summary, summary table) — a run that stopped early says why in its summary's
    ``stopped`` — and the exception that stopped the batch from Python (Ctrl-C, the progress
    callable's) or None. Runs on a local rayon pool of ``workers`` threads (None: one per
    core) with the GIL released."""
