"""phocp: morphing- and flapping-wing robots as trees of rigid bodies, the geometric
port-Hamiltonian way, simulated with IDAS and optimised with IPOPT through CasADi."""
__version__ = "0.1.0"

from . import inertia, lie, profiles
from .assemble import System, assemble
from .drives import Drive, Effort, SpringDamper, Velocity
from .joints import Fixed, Joint, Prismatic, Revolute, Screw
from .model import TESTBED_DOFS, Model, ModelError, pose
from .result import Result, load_result
from .simulate import SimulationError, SimulationInterrupted, simulate

__all__ = [
    "__version__", "inertia", "lie", "profiles",
    "Model", "ModelError", "pose", "TESTBED_DOFS",
    "Joint", "Revolute", "Prismatic", "Screw", "Fixed",
    "Drive", "Velocity", "Effort", "SpringDamper",
    "System", "assemble", "simulate", "SimulationError", "SimulationInterrupted",
    "Result", "load_result",
]
