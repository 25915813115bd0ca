"""Trial data: OpenSim Storage / TRC / GRF / ExternalLoads / C3D readers and writers, processing, trials.

Units inside collocate: s, rad, m, N, N·m; frame: OpenSim ground (Y up, X forward, Z right).
"""

from .c3d import read_c3d
from .grf import (Channel, ExternalForceSpec, GroundReactions, classify_label, combine, cop_from_moment,
                  grf_table, mapping_from_external_loads, read_external_loads, read_grf, to_cop,
                  write_external_loads)
from .processing import (GaitEvents, detect_events, lowpass, resample, resample_linear, spline_derivatives,
                         stance_windows)
from .storage import DataWarning, Table, read_storage, write_storage
from .trc import Markers, read_trc, write_trc
from .trial import (FootReaction, Kinematics, Trial, coordinate_name, is_translational, load_trial,
                    model_mass_kg, parse_mapping, read_coordinates)

__all__ = [
    "Channel", "DataWarning", "ExternalForceSpec", "FootReaction", "GaitEvents", "GroundReactions", "Kinematics",
    "Markers", "Table", "Trial", "classify_label", "combine", "cop_from_moment", "coordinate_name",
    "detect_events", "grf_table", "is_translational", "load_trial", "lowpass", "mapping_from_external_loads",
    "model_mass_kg", "parse_mapping", "read_c3d", "read_coordinates", "read_external_loads", "read_grf",
    "read_storage", "read_trc", "resample", "resample_linear", "spline_derivatives", "stance_windows",
    "to_cop", "write_external_loads", "write_storage", "write_trc",
]
