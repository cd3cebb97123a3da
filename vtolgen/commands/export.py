"""`vtolgen export --config FILE --out FILE.h [--dt-max S] [--function NAME [--plant]]`: the
config as C for a flight stack or a simulation, the one writer of a vtolgen_rt_params
initializer from a config (every number formatted by vtolgen/export.py lit).
  - default: the header of vtolgen/export.py (VTOLGEN_EXPORT_RT_PARAMS, the parameter table);
  - --function NAME: `static void NAME(vtolgen_rt_params *p)` filling the same members with the
    same literals (a stack that fills its own struct, the C demo, the C tests), and with
    --plant also `static void NAME_plant(vtolgen_real F_d[3], vtolgen_real *eps_M)`, the
    config's [plant] disturbance (simulations only: a flight stack building with -Werror has
    no use for it).
The config is checked with the runtime's own rules (vtolgen.validation) in double and float
before anything is written: a header that init would reject is never produced. A config with
a [gains] saturation_width c (the length-unit extension) is checked in its unit: its header
holds the SI parameters and VTOLGEN_EXPORT_LENGTH_UNIT, for vtolgen_units_params before init
(init on the SI numbers as they are refuses gains tuned for the width, as the paper's
widths would).
Exit status: 0 written, 2 bad config or arguments (the message names the key)."""
import sys
from pathlib import Path

import numpy as np

from vtolgen import validation

from vtolgen import export


def add_arguments(p):
    p.add_argument("--config", required=True, help="the TOML config (configs/*.toml)")
    p.add_argument("--out", required=True, help="the header to write, e.g. vtolgen_params.h")
    p.add_argument("--dt-max", type=float, default=None,
                   help="largest accepted step dt, s (default: the config's [runtime] dt_max)")
    p.add_argument("--function", default=None, metavar="NAME",
                   help="write `static void NAME(vtolgen_rt_params *p)` instead of the "
                        "VTOLGEN_EXPORT_RT_PARAMS header")
    p.add_argument("--plant", action="store_true",
                   help="with --function: also NAME_plant, the config's [plant] disturbance "
                        "(for simulations, e.g. the C demo)")


def assignments(cfg, dt_max):
    """(member designator, literal) per number of vtolgen_rt_params, in struct order: the
    members of export.rows, the values of export.rt_values, the literals of export.lit."""
    vals = export.rt_values(cfg, dt_max)
    flat = np.concatenate([np.asarray(vals[f.name], dtype=float).ravel()
                           for f, _ in export.fields(cfg.drag is not None)])
    members = [r[2] for r in export.rows(cfg)]
    assert len(members) == flat.size
    return [(m, export.lit(v)) for m, v in zip(members, flat)]


def function_source(cfg, dt_max, function, banner, plant=False):
    """C source of `static void FUNCTION(vtolgen_rt_params *p)` (every number of
    vtolgen_rt_params, as in VTOLGEN_EXPORT_RT_PARAMS); with `plant`, also `static void
    FUNCTION_plant(vtolgen_real F_d[3], vtolgen_real *eps_M)`: the [plant] disturbance."""
    lines = [banner, '#include "vtolgen_runtime.h"\n', f"/* from {Path(cfg.path).name} */"]
    c = getattr(cfg, "saturation_width", 1.0)
    if c != 1.0:   # the length-unit extension (vtolgen_units.h): the unit goes with the numbers
        lines.append(f"/* gains.saturation_width = {c:.17g} m (length-unit extension): fly "
                     f"these SI parameters with vtolgen_units_params / vtolgen_units_step and "
                     f"c = {function.upper()}_LENGTH_UNIT */\n"
                     f"#define {function.upper()}_LENGTH_UNIT {export.lit(c)}")
    lines.append(f"static void {function}(vtolgen_rt_params *p)\n{{")
    lines += [f"  p->{m} = {v};" for m, v in assignments(cfg, dt_max)]
    lines.append("}\n")
    if plant:
        fd = cfg.plant["disturbance_force"]
        lines += [f"static void {function}_plant(vtolgen_real F_d[3], vtolgen_real *eps_M)\n{{",
                  *[f"  F_d[{i}] = {export.lit(fd[i])};" for i in range(3)],
                  f"  *eps_M = {export.lit(cfg.plant['eps_M'])};", "}\n"]
    return "\n".join(lines)


def run(args):
    if args.plant and not args.function:
        sys.stderr.write("vtolgen export: --plant needs --function NAME\n")
        return 2
    try:
        cfg = validation.load_config(args.config, "double")
        dt_max = export.dt_max_of(cfg, args.dt_max)
        for precision in ("double", "float"):
            validation.check_config(cfg, precision, dt_max)
        if args.function:
            banner = (f"/* written by `vtolgen export --function {args.function}` from "
                      f"{args.config} (sha256 {export.config_sha256(cfg.path)})"
                      " — do not edit, do not commit */\n")
            out = export.write_text(args.out, function_source(cfg, dt_max, args.function, banner,
                                                   plant=args.plant))
        else:
            out = export.write(cfg, args.out, dt_max, config_label=args.config)
    except (*validation.ERRORS, ValueError) as e:
        sys.stderr.write(f"vtolgen export: {e}\n")
        return 2
    what = f"{args.function}" if args.function else f"{len(export.rows(cfg))} parameters"
    sys.stdout.write(f"wrote {out} ({what}) from {args.config}\n")
    return 0
