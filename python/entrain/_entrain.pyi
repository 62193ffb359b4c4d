"""Type stubs of the native module (the Rust crate python/src); see the docstrings there."""

from typing import Any, Dict, List, Literal, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

ArrayLike = Union[float, Sequence[float], npt.NDArray[np.float64]]
Vec3 = Sequence[float]
Errors = Literal["raise", "nan"]
Shape = Literal["rectangular", "half_sine", "triangular"]

def check(path: str, set: Optional[List[str]] = None, allow_large: bool = False) -> Dict[str, Any]: ...
def run(
    path: str,
    out: Optional[str] = None,
    threads: Optional[int] = None,
    force: bool = False,
    resume: bool = False,
    quiet: bool = True,
    set: Optional[List[str]] = None,
    allow_large: bool = False,
) -> Dict[str, Any]: ...
def read_columns(path: str) -> Dict[str, Union[npt.NDArray[Any], List[str]]]: ...
def impulse_events(
    time: Sequence[float], force: Sequence[float], critical: float
) -> Dict[str, npt.NDArray[np.float64]]: ...
def pockets(
    grain_centres: npt.ArrayLike,
    grain_radii: npt.ArrayLike,
    support_centres: npt.ArrayLike,
    support_radii: npt.ArrayLike,
    density: float = 7850.0,
    flow: Vec3 = (1.0, 0.0, 0.0),
    gravity: Vec3 = (0.0, 0.0, -9.81),
    mass_model: Literal["rolling", "sliding"] = "rolling",
    contact_tolerance: float = 1e-9,
    threads: int = 1,
) -> Dict[str, Any]: ...

class Pivot:
    """The rolling motion of a grain out of its pocket and the model's answers over arrays."""

    @staticmethod
    def tetrahedral(
        d_grain: float,
        d_bed: float,
        density: float = 7850.0,
        angle: float = 0.0,
        gravity: float = 9.81,
        slope: float = 0.0,
        mass_model: Literal["rolling", "sliding"] = "rolling",
    ) -> "Pivot": ...
    @staticmethod
    def from_spheres(
        grain_centre: Vec3,
        grain_radius: float,
        support_centres: Sequence[Vec3],
        support_radii: Sequence[float],
        density: float = 7850.0,
        flow: Vec3 = (1.0, 0.0, 0.0),
        gravity: Vec3 = (0.0, 0.0, -9.81),
        mass_model: Literal["rolling", "sliding"] = "rolling",
        contact_tolerance: float = 1e-9,
    ) -> "Pivot": ...
    @staticmethod
    def from_scenario(path: str, set: Optional[List[str]] = None) -> "Pivot": ...
    @property
    def theta0(self) -> float: ...
    @property
    def path_radius(self) -> float: ...
    @property
    def contact_axis_distance(self) -> float: ...
    @property
    def diameter(self) -> float: ...
    @property
    def mass(self) -> float: ...
    @property
    def modified_mass(self) -> float: ...
    @property
    def weight(self) -> float: ...
    @property
    def t_ff(self) -> float: ...
    @property
    def static_threshold(self) -> float: ...
    @property
    def climb(self) -> float: ...
    @property
    def pivoting(self) -> List[int]: ...
    @property
    def axis(self) -> List[float]: ...
    @property
    def axis_point(self) -> List[float]: ...
    @property
    def downstream(self) -> List[float]: ...
    def closed_duration(self, f_over_w: ArrayLike, lam: float, errors: Errors = "raise", threads: int = 1) -> Any: ...
    def closed_force(self, duration: ArrayLike, lam: float, errors: Errors = "raise", threads: int = 1) -> Any: ...
    def closed_mobility(
        self, f_over_w: ArrayLike, duration: ArrayLike, errors: Errors = "raise", threads: int = 1
    ) -> Any: ...
    def critical_duration(
        self,
        f_over_w: ArrayLike,
        lam: float,
        shape: Shape = "rectangular",
        peak_at: Optional[float] = None,
        rtol: float = 1e-9,
        errors: Errors = "raise",
        threads: int = 1,
    ) -> Any: ...
    def critical_force(
        self,
        duration: ArrayLike,
        lam: float,
        shape: Shape = "rectangular",
        peak_at: Optional[float] = None,
        rtol: float = 1e-9,
        errors: Errors = "raise",
        threads: int = 1,
    ) -> Any: ...
    def mobility(
        self,
        f_over_w: ArrayLike,
        duration: ArrayLike,
        shape: Shape = "rectangular",
        peak_at: Optional[float] = None,
        errors: Errors = "raise",
        threads: int = 1,
    ) -> Any: ...
    def _rust_loop_critical_duration(self, f_over_w: List[float], lam: float) -> Tuple[List[float], float]: ...

class Law:
    """A contact law (normal, tangential, rolling)."""

    @staticmethod
    def from_ron(text: str) -> "Law": ...
    @staticmethod
    def from_file(path: str) -> "Law": ...
    @staticmethod
    def from_scenario(path: str, set: Optional[List[str]] = None) -> "Law": ...
    @staticmethod
    def linear(
        stiffness: float,
        damping_ratio: Optional[float] = None,
        restitution: Optional[float] = None,
        friction: Optional[float] = None,
        shear_stiffness: Optional[float] = None,
        shear_damping_ratio: float = 0.0,
        sliding: Literal["full_dashpot", "no_dashpot", "cap_sum"] = "full_dashpot",
        tension: Literal["allowed", "cut_off"] = "allowed",
    ) -> "Law": ...
    @staticmethod
    def hertz(
        youngs_modulus: float,
        poisson_ratio: float,
        restitution: float,
        friction: Optional[float] = None,
        shear_damping_ratio: float = 0.0,
        sliding: Literal["full_dashpot", "no_dashpot", "cap_sum"] = "full_dashpot",
        tension: Literal["allowed", "cut_off"] = "allowed",
    ) -> "Law": ...
    @property
    def name(self) -> str: ...
    @property
    def ron(self) -> str: ...
    def evaluate(
        self,
        overlap: ArrayLike,
        normal_velocity: Optional[ArrayLike] = None,
        tangential_velocity: Optional[ArrayLike] = None,
        radius: float = 0.004,
        partner_radius: Optional[float] = None,
        density: float = 7850.0,
        partner_density: Optional[float] = None,
        dt: float = 1e-6,
        history: bool = False,
    ) -> Dict[str, npt.NDArray[Any]]: ...

class Engine:
    """A discrete-element engine: fixed bed spheres, mobile spheres, walls, external forces."""

    def __init__(
        self,
        law: Law,
        bed_centres: Optional[Sequence[Vec3]] = None,
        bed_radii: Optional[Sequence[float]] = None,
        gravity: Vec3 = (0.0, 0.0, -9.81),
        dt: Optional[float] = None,
        safety: float = 0.5,
        coordination: int = 3,
    ) -> None: ...
    @staticmethod
    def from_scenario(
        path: str, set: Optional[List[str]] = None, grain: bool = True, settle: bool = True
    ) -> "Engine": ...
    def copy(self) -> "Engine": ...
    def add_sphere(self, position: Vec3, radius: float, density: float) -> int: ...
    def add_plane(self, point: Vec3, normal: Vec3) -> None: ...
    def set_velocity(self, body: int, velocity: Vec3) -> None: ...
    def set_angular_velocity(self, body: int, angular_velocity: Vec3) -> None: ...
    def set_position(self, body: int, position: Vec3) -> None: ...
    def add_pulse(
        self,
        body: int,
        direction: Vec3,
        amplitude: float,
        duration: float,
        start: float = 0.0,
        shape: Shape = "rectangular",
        peak_at: Optional[float] = None,
    ) -> None: ...
    def add_record(
        self, body: int, direction: Vec3, time: Sequence[float], force: Sequence[float], start: float = 0.0
    ) -> None: ...
    def clear_forces(self) -> None: ...
    def resolve(self) -> float: ...
    def step(self, n: int = 1) -> None: ...
    def run_for(self, duration: float) -> None: ...
    def run_until(
        self,
        limit: float,
        body: int = 0,
        displacement: Optional[float] = None,
        rest_speed: Optional[float] = None,
        rest_spin: float = ...,
        rest_duration: float = 0.0,
    ) -> Literal["displacement", "at_rest", "time_limit"]: ...
    def __len__(self) -> int: ...
    @property
    def time(self) -> float: ...
    @property
    def dt(self) -> float: ...
    @property
    def steps(self) -> int: ...
    @property
    def law(self) -> str: ...
    @property
    def positions(self) -> npt.NDArray[np.float64]: ...
    @property
    def velocities(self) -> npt.NDArray[np.float64]: ...
    @property
    def angular_velocities(self) -> npt.NDArray[np.float64]: ...
    @property
    def contact_forces(self) -> npt.NDArray[np.float64]: ...
    @property
    def external_forces(self) -> npt.NDArray[np.float64]: ...
    @property
    def radii(self) -> npt.NDArray[np.float64]: ...
    @property
    def masses(self) -> npt.NDArray[np.float64]: ...
    @property
    def bed(self) -> Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
    def track_energy(self, on: bool) -> None: ...
    def set_energy(self, mode: Literal["account", "guard", "off"]) -> None: ...
    def energies(self) -> Dict[str, float]: ...
