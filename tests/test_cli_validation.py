"""One validation for every front-end: each bad config value, run through every command that
takes a config (eval with both backends, sim with the runtime, the CasADi twin and a peer,
gains, bench, soak, export, export --function), gives the same named error, exit status 2, and the C runtime's vtolgen_rt_init
names the same status (vtolgen/validation.py mirrors runtime/vtolgen_runtime.c)."""
import re
from pathlib import Path

import numpy as np
import pytest

from vtolgen import validation

from vtolgen.paths import DEFAULT_CONFIG, RUNTIME
from vtolgen.cli import main
from vtolgen.derive import config as config_mod
from vtolgen.verify.bindings.runtime import Runtime, RuntimeInitError

SPD_NOT = "[[0.01, 0.0, 0.0], [0.0, -0.01, 0.0], [0.0, 0.0, 0.018]]"
ASYM = "[[0.01, 0.002, 0.0], [0.0, 0.01, 0.0], [0.0, 0.0, 0.018]]"
GAMMA_SINGULAR = "[[0.036, 0.0, 0.0], [0.0, 0.036, 0.0], [0.0, 0.0, 0.0]]"
ZERO3 = "[[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]"

# (key, new value, status, precision): each breaks one rule of vtolgen_rt_init
BAD_VALUES = [
    ("mass", "-1.0", "ERR_MASS", "double"),
    ("mass", "0.0", "ERR_MASS", "double"),
    ("gravity", "0.0", "ERR_GRAVITY", "double"),
    ("inertia", SPD_NOT, "ERR_INERTIA", "double"),
    ("inertia", ASYM, "ERR_INERTIA", "double"),
    ("k1", "0.0", "ERR_K1", "double"),
    ("kv", "-1.75", "ERR_KV", "double"),
    ("k_theta", "0.0", "ERR_K_THETA", "double"),
    ("Gamma_v", GAMMA_SINGULAR, "ERR_GAMMA_V", "double"),
    ("K_q", ASYM, "ERR_K_Q", "double"),
    ("K_w", ZERO3, "ERR_K_W", "double"),
    ("gamma_q", "0.0", "ERR_GAMMA_Q", "double"),
    ("gamma_theta1", "-0.2", "ERR_GAMMA_THETA1", "double"),
    ("gamma_theta2", "0.0", "ERR_GAMMA_THETA2", "double"),
    ("gamma_theta3", "0.0", "ERR_GAMMA_THETA3", "double"),
    ("delta_a", "12.0", "ERR_DELTA_A", "double"),
    ("delta_b", "0.0", "ERR_DELTA_B", "double"),
    ("eps_alpha", "0.0", "ERR_EPS_ALPHA", "double"),
    ("eps_alpha", "[0.3, -0.3, 0.05]", "ERR_EPS_ALPHA", "double"),   # one margin per estimate
    ("eps_alpha", "[0.3, 0.3, 0.0]", "ERR_EPS_ALPHA", "double"),
    ("eps_alpha", "[5.0, 0.3, 0.3]", "ERR_MU_D3_BAR", "double"),    # theta1_hat's margin in (59)
    ("delta_alpha", "0.0", "ERR_DELTA_ALPHA", "double"),
    ("delta_alpha", "1e-170", "ERR_DELTA_ALPHA", "double"),   # delta_alpha^2 underflows
    ("delta_r", "-1.0", "ERR_DELTA_R", "double"),
    ("delta_r", "0.0", "ERR_DELTA_R", "double"),
    ("delta_rz", "10.0", "ERR_DELTA_RZ", "double"),
    ("delta_rz", "-1.0", "ERR_DELTA_RZ", "double"),
    ("k1", "5.0", "ERR_MU_D3_BAR", "double"),                # (59): mu_d3_bar >= g
    ("mass", "1e39", "ERR_MASS", "float"),                   # overflows float
    ("eps_alpha", "1e-21", "ERR_DERIVED", "float"),          # k_alpha (24) overflows float
    ("thrust_max", "5.0", "ERR_THRUST_LIMITS", "double"),    # below the hover thrust m g
    ("thrust_min", "12.0", "ERR_THRUST_LIMITS", "double"),   # above it
    ("torque_max", "[0.1, -0.1, 0.05]", "ERR_TORQUE_LIMITS", "double"),
]
# type and structure errors of the TOML (no C counterpart): the message names file and key
BAD_TYPES = [
    ("mass", '"1.0"', "vehicle.mass: expected a number, got a string '1.0'"),
    ("mass", "true", "vehicle.mass: expected a number, got a boolean True"),
    ("mass", "1e400", "vehicle.mass: overflow: 1e400 is beyond the double range"),
    ("inertia", "[[0.01, 0.0, 0.0], [0.0, true, 0.0], [0.0, 0.0, 0.018]]",
     "vehicle.inertia: expected a 3x3 matrix of numbers"),
    ("k1", '"0.07"', "gains.k1: expected a number, got a string"),
    ("n", "1.0", "projection.n: expected a non-negative integer, got a number 1.0"),
    ("coupling", '"no"', "plant.coupling: expected true or false, got a string 'no'"),
    ("disturbance_force", "[0.6, -0.4, false]", "plant.disturbance_force: expected 3 numbers"),
    ("eps_alpha", "[0.3, 0.3]", "projection.eps_alpha: expected a number or 3 numbers"),
    ("eps_alpha", '"0.3"', "projection.eps_alpha: expected a number or 3 numbers"),
]


def variant(tmp_path, key, value):
    text = DEFAULT_CONFIG.read_text()
    pat = re.compile(r"^" + re.escape(key) + r" = (\[\[.*?\]\]|\[.*?\]|\S+)", re.M | re.S)
    p = tmp_path / "bad.toml"
    if pat.search(text):
        p.write_text(pat.sub(lambda m: f"{key} = {value}", text, count=1))
    else:   # an optional [vehicle] key (the actuator limits, an extension)
        assert key in ("thrust_min", "thrust_max", "torque_max"), key
        p.write_text(text.replace("[vehicle]\n", f"[vehicle]\n{key} = {value}\n", 1))
    return p


def command_lines(path, precision):
    """Every front-end that takes a config, as argv."""
    cfg = str(path)
    evals = [["eval", "--config", cfg, "--backend", "c", "--precision", precision]]
    if precision == "double":
        evals.append(["eval", "--config", cfg, "--backend", "casadi"])
        others = [["sim", "hover-wind", "--config", cfg, "--duration", "0.02",
                   "--no-progress", "--controller", c] for c in ("adaptive", "adaptive-casadi",
                                                                 "lee")]
        others += [["gains", "--config", cfg]]
    else:
        others = []
    runtime_users = [["bench", "--config", cfg, "--quick"],
                     ["soak", "short", "--config", cfg],
                     ["export", "--config", cfg, "--out", str(Path(cfg).with_name("params.h")),
                      "--function", "vtolgen_config_rt_params", "--plant"],
                     ["export", "--config", cfg, "--out", str(Path(cfg).with_name("export.h"))]]
    return evals + others + runtime_users


@pytest.mark.parametrize("key, value, status, precision", BAD_VALUES,
                         ids=[f"{k}={v[:12]}-{p}" for k, v, _, p in BAD_VALUES])
def test_each_bad_value_same_named_error_in_every_command(tmp_path, capsys, key, value, status,
                                                          precision):
    path = variant(tmp_path, key, value)
    cfg = config_mod.load(path)
    # the C runtime is the reference
    with pytest.raises(RuntimeInitError) as e:
        Runtime(cfg, precision)
    assert e.value.status == status
    with pytest.raises(validation.ValidationError) as e:
        validation.check_config(cfg, precision)
    assert e.value.status == status
    where = {"ERR_MU_D3_BAR": f"{path}: (59)", "ERR_DERIVED": "k_alpha1, k_alpha2, k_alpha3 overflow float",
             "ERR_THRUST_LIMITS": f"{path}: vehicle.thrust_min/thrust_max",
             "ERR_TORQUE_LIMITS": f"{path}: vehicle.torque_max"}.get(status)
    for argv in command_lines(path, precision):
        rc = main(argv)
        err = capsys.readouterr().err
        assert rc == 2, (argv, err)
        assert f": {status}: " in err, (argv, err)
        assert str(path) in err, (argv, err)
        assert (where or validation.section_key(key)) in err, (argv, err)
        assert "Traceback" not in err
    assert not any(path.with_name(n).exists() for n in ("params.h", "export.h"))


@pytest.mark.parametrize("key, value, message", BAD_TYPES, ids=[k for k, _, _ in BAD_TYPES])
def test_each_bad_type_same_message_in_every_command(tmp_path, capsys, key, value, message):
    path = variant(tmp_path, key, value)
    for argv in command_lines(path, "double"):
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert f"{path}: {message}" in err, (argv, err)


def test_projection_n_zero_refused_everywhere(tmp_path, capsys):
    path = variant(tmp_path, "n", "0")
    for argv in command_lines(path, "double") + [["generate", "--config", str(path), "--out",
                                                  str(tmp_path / "gen")]]:
        assert main(argv) == 2, argv
        err = capsys.readouterr().err
        assert f"{path}: projection.n: ERR_PROJECTION_N" in err, (argv, err)
    assert not (tmp_path / "gen").exists()


def test_status_table_is_the_headers():
    """Names, values and requirement texts of validation.STATUS are those of the C enum."""
    text = (RUNTIME / "vtolgen_runtime.h").read_text()
    enum = text[text.index("typedef enum {"):text.index("} vtolgen_rt_status;")]
    found = {}
    for m in re.finditer(r"VTOLGEN_RT_(\w+) = (\d+),?[ \t]*(?:/\*(.*?)\*/)?", enum, re.S):
        comment = " ".join(w for w in (m.group(3) or "").split() if w != "*")
        found[m.group(1)] = (int(m.group(2)), comment.replace("vtolgen_real", "vtolgen_real"))
    assert set(found) == set(validation.STATUS)
    for name, (value, comment) in found.items():
        assert validation.STATUS[name][0] == value, name
        if comment:
            assert validation.STATUS[name][1] == comment, name
    defines = dict(re.findall(r"#define VTOLGEN_RT_(QUAT_TOL|INPUT_MAX|SYM_TOL) \w+\(([^)]+)\)",
                              text))
    assert float(defines["QUAT_TOL"]) == validation.QUAT_TOL
    assert float(defines["INPUT_MAX"]) == validation.INPUT_MAX
    assert float(defines["SYM_TOL"]) == validation.SYM_TOL
    sing = re.findall(r"#define VTOLGEN_RT_SINGULAR_TOL \w+\(([^)]+)\)", text)
    assert sorted(map(float, sing)) == sorted(validation.SINGULAR_TOL.values())


def test_default_and_theorem_configs_pass(cfg):
    from vtolgen.paths import CONFIGS
    for path in (DEFAULT_CONFIG, CONFIGS / "theorem.toml"):
        c = config_mod.load(path)
        for precision in ("double", "float"):
            validation.check_config(c, precision)
            Runtime(c, precision)   # and the C agrees


def test_spd_boundary_agrees_with_the_c(cfg):
    """Near-singular and slightly asymmetric matrices: the mirror decides as the C does."""
    rng = np.random.default_rng(3)
    for trial in range(40):
        A = np.diag(rng.uniform(0.5, 2.0, 3))
        kind = trial % 4
        if kind == 0:      # asymmetry around the 1e-6 relative tolerance
            A[0, 1] += rng.choice([0.5e-6, 2e-6]) * np.max(np.abs(A))
        elif kind == 1:    # a pivot around 64 eps max|A|
            A[2, 2] = rng.choice([10.0, 200.0]) * np.finfo(float).eps * np.max(np.abs(A))
        elif kind == 2:
            A[1, 1] = -A[1, 1]
        c = cfg.replace(inertia=A)
        try:
            Runtime(c)
            c_status = "OK"
        except RuntimeInitError as e:
            c_status = e.status
        try:
            validation.check_config(c)
            py_status = "OK"
        except validation.ValidationError as e:
            py_status = e.status
        assert py_status == c_status, (trial, A.tolist())
