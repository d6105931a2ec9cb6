"""casadi code generation: the compiled C equals the casadi/Pinocchio evaluation on random inputs."""

import numpy as np
import pinocchio as pin
import pytest

from imupipe.control.symbolic import symbolic_dynamics
from imupipe.io.c_export import CompiledFunction, compile_shared, export_c, time_per_call_c


def _double_pendulum():
    model = pin.Model()
    j1 = model.addJoint(0, pin.JointModelRY(), pin.SE3.Identity(), "j1")
    model.appendBodyToJoint(
        j1, pin.Inertia(3.0, np.array([0, 0, 0.4]), np.diag([0.1, 0.2, 0.1])), pin.SE3.Identity()
    )
    j2 = model.addJoint(j1, pin.JointModelRY(), pin.SE3(np.eye(3), np.array([0, 0, 0.8])), "j2")
    model.appendBodyToJoint(
        j2, pin.Inertia(2.0, np.array([0, 0, 0.3]), np.diag([0.05, 0.1, 0.05])), pin.SE3.Identity()
    )
    return model


def test_compiled_forward_dynamics_matches_pinocchio(tmp_path):
    model = _double_pendulum()
    data = model.createData()
    sym = symbolic_dynamics(model)
    export = export_c(sym.fd, tmp_path, "dp_fd")
    compiled = CompiledFunction(compile_shared(export), export)
    rng = np.random.default_rng(0)
    for _ in range(20):
        q, v, tau = rng.uniform(-2, 2, 2), rng.uniform(-3, 3, 2), rng.uniform(-30, 30, 2)
        y = compiled(np.concatenate([q, v, tau]))
        np.testing.assert_allclose(y, pin.aba(model, data, q, v, tau), rtol=1e-9, atol=1e-9)
    per_call = time_per_call_c(export, np.zeros(6), calls=20000)
    assert 0 < per_call < 1e-3  # far inside a 1 kHz control period


def test_a_file_where_the_folder_should_be_is_one_line(tmp_path):
    """The C export is written in io: an output path that cannot be a folder is an OutputError naming it."""
    from imupipe.errors import OutputError

    blocker = tmp_path / "c"
    blocker.write_text("not a folder")
    sym = symbolic_dynamics(_double_pendulum())
    with pytest.raises(OutputError, match="c: exists and is not a folder") as err:
        export_c(sym.fd, blocker, "dp_fd")
    assert "\n" not in str(err.value)
    assert blocker.read_text() == "not a folder"
