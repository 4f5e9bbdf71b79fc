"""One table: every public entry point with its bad inputs -> exception type and a message naming the parameter.

Also: read-only, non-contiguous and integer arrays are accepted and never modified.
"""

import math

import numpy as np
import pytest

import roadform as rf
from roadform.errors import InputError, ParameterError, ParameterTypeError, RoadformError
from roadform.presets import EBZ200

NAN, INF = math.nan, math.inf
M = EBZ200.machine
RECT = rf.DesignSection.rectangle(5.0, 4.6)

CASES = [
    # (name, call, exception, fragment of the message)
    ("simulate_swing rtol", lambda: rf.simulate_swing(EBZ200, (0, 1), rf.HarmonicLoad(), rtol=-1), ParameterError, "rtol"),
    ("simulate_swing t_span", lambda: rf.simulate_swing(EBZ200, (0, NAN), rf.HarmonicLoad()), ParameterError, "t_span"),
    ("simulate_swing load", lambda: rf.simulate_swing(EBZ200, (0, 1), "load"), ParameterTypeError, "load"),
    ("simulate_swing band", lambda: rf.simulate_swing(EBZ200, (0, 1), rf.CuttingLoad.from_config(EBZ200),
                                                      resonance_band=2.0), ParameterError, "resonance_band"),
    ("HarmonicLoad", lambda: rf.HarmonicLoad(amplitudes=[1.0], frequencies=[INF]), ParameterError, "frequencies"),
    ("SampledLoad", lambda: rf.SampledLoad([0.0, 1.0], [0.0, NAN]), ParameterError, "moments"),
    ("BoomDynamics", lambda: rf.BoomDynamics(**{**vars(EBZ200.dynamics), "head_mass": 0.0}), ParameterError, "head_mass"),
    ("HeadGeometry", lambda: rf.HeadGeometry(0.4, 3.5, 1.0, 0.5), ParameterError, "crown_half_angle"),
    ("Operation", lambda: rf.Operation(lift_angle=2.0, feed_step=0.5), ParameterError, "lift_angle"),
    ("config from_dict", lambda: rf.RoadheaderConfig.from_dict({"name": "x"}), ParameterError, "required"),
    ("forward_kinematics", lambda: rf.forward_kinematics(M, [0.0, INF], 0.5), ParameterError, "theta1"),
    ("forward_kinematics shape", lambda: rf.forward_kinematics(M, np.zeros(3), np.zeros(2)), InputError, ""),
    ("inverse_kinematics reach", lambda: rf.inverse_kinematics(M, 100.0, 4.0), ParameterError, "X"),
    ("inverse_kinematics target", lambda: rf.inverse_kinematics(M, 0.0, 4.0, target="tip"), ParameterError, "target"),
    ("roof_profile swing", lambda: rf.roof_profile(EBZ200, n_cuts=5, swing=[0.1] * 3), ParameterError, "swing"),
    ("roof_profile step", lambda: rf.roof_profile(EBZ200, step=-1.0), ParameterError, "step"),
    ("roof_profile theta2", lambda: rf.roof_profile(EBZ200, theta2=NAN), ParameterError, "theta2"),
    ("Profile.z", lambda: rf.roof_profile(EBZ200, n_cuts=5).z([NAN]), ParameterError, "y"),
    ("Profile.z outside", lambda: rf.roof_profile(EBZ200, n_cuts=5).z([1e3]), InputError, ""),
    ("roof_surface grid", lambda: rf.roof_surface(EBZ200, 0.0, 0.7, 0.0, 0.0, [0.0, -1.0], [1, 2]), ParameterError, "x"),
    ("roof_surface joints", lambda: rf.roof_surface(EBZ200, NAN, 0.7, 0.0, 0.0, [0.0, 1.0], [1, 2]), ParameterError, "theta1"),
    ("CuttingLoad", lambda: rf.CuttingLoad.from_config(EBZ200, head_speed=-1.0), ParameterError, "head_speed"),
    ("PickLayout", lambda: rf.PickLayout([-0.1], [0.3], [0.0], [NAN]), ParameterError, "skew"),
    ("EvansLaw", lambda: rf.EvansLaw(1e6, -1.0, 1.4), ParameterError, "compressive_strength"),
    ("DesignSection", lambda: rf.DesignSection.arch(5.0, 3.0, -1.0), ParameterError, "rise"),
    ("plan_cutting", lambda: rf.plan_cutting(EBZ200, RECT, n_cycles=0), ParameterError, "n_cycles"),
    ("plan_cutting speed", lambda: rf.plan_cutting(EBZ200, RECT, sweep_speed=NAN), ParameterError, "sweep_speed"),
    ("simulate_roadway cycles", lambda: rf.simulate_roadway(EBZ200, RECT, n_cycles=2, load="none"),
     ParameterError, "n_cycles"),
    ("simulate_roadway load", lambda: rf.simulate_roadway(EBZ200, RECT, load="heavy"), ParameterError, "load"),
    ("simulate_roadway grid", lambda: rf.simulate_roadway(EBZ200, RECT, grid_spacing=0.0), ParameterError,
     "grid_spacing"),
    ("simulate_roadway section", lambda: rf.simulate_roadway(EBZ200, "arch"), ParameterTypeError, "section"),
    ("align_scan reference", lambda: rf.align_scan(rf.Scan(np.zeros((6, 3))), 5), ParameterTypeError, "reference"),
    ("Scan", lambda: rf.Scan(np.zeros((6, 2))), InputError, "shape"),
    ("sweep axes", lambda: rf.sweep(EBZ200, {"lift_angle_deg": []}), ParameterError, "lift_angle_deg"),
    ("sweep field", lambda: rf.sweep(EBZ200, {"colour": [1]}), ParameterError, "field"),
    ("StudySettings", lambda: rf.study.StudySettings(n_cuts=2), ParameterError, "n_cuts"),
    ("calibrate_swing_range", lambda: rf.calibrate_swing_range(EBZ200, (1.0, 2.0)), ParameterError, "target_deg"),
]


@pytest.mark.parametrize("name, call, exc, fragment", CASES, ids=[c[0] for c in CASES])
def test_bad_input_is_rejected_clearly(name, call, exc, fragment):
    with pytest.raises(exc) as info:
        call()
    assert isinstance(info.value, RoadformError)
    assert fragment in str(info.value)
    if isinstance(info.value, ParameterError):
        assert "allowed" in str(info.value)  # names the allowed range


def frozen(a):
    a = np.array(a)
    a.flags.writeable = False
    return a


def test_read_only_strided_and_integer_arrays_are_accepted_unmodified():
    t_eval = frozen(np.linspace(0.0, 1.0, 41)[::2])  # read-only and non-contiguous
    keep = t_eval.copy()
    res = rf.simulate_swing(EBZ200, (0, 1), rf.HarmonicLoad(constant=1e5), t_eval=t_eval)
    np.testing.assert_array_equal(t_eval, keep)
    np.testing.assert_array_equal(res.t, keep)

    theta1 = frozen(np.linspace(-0.3, 0.3, 21)[::2])
    d0 = frozen(np.zeros(11, dtype=np.int64))  # integers convert
    pose = rf.forward_kinematics(M, theta1, 0.7, 0.0, d0)
    assert pose.matrix.shape == (11, 4, 4) and np.all(np.isfinite(pose.matrix))
    x, y = frozen(np.linspace(-1.0, 1.0, 41)[::2]), frozen(np.linspace(5.5, 8.0, 31))
    s = rf.roof_surface(EBZ200, theta1, 0.7, 0.0, d0, x, y)
    assert s.z.shape == (31, 21)
    np.testing.assert_array_equal(theta1, np.linspace(-0.3, 0.3, 21)[::2])
    swing = frozen(np.full(6, 0.01))
    rf.roof_profile(EBZ200, n_cuts=6, swing=swing)
    assert np.all(swing == 0.01)


def test_empty_arrays():
    res = rf.simulate_swing(EBZ200, (0, 0.1), rf.HarmonicLoad(), t_eval=[])
    assert res.t.size == 0
    assert rf.CuttingLoad.from_config(EBZ200).moment(np.zeros(0)).size == 0
    with pytest.raises(ParameterError):
        rf.PickLayout([], [], [], [])
