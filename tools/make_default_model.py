"""Generate models/default.json, ocp's embedded default body model.

It is OpenSim's gait2392 model (``gait2392_thelen2003muscle.osim``, which
OpenSim installs as ``gait2392_simbody.osim``) imported unchanged by
:func:`ocp.model.osim.import_osim`, with ocp's default foot contact points
(:mod:`ocp.model.contacts`) and a header citing where its numbers come from.
This script is the documented derivation of that file; tests do not run it.

    python tools/make_default_model.py [--osim PATH] [--out models/default.json]
"""
from __future__ import annotations

import argparse
import dataclasses
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ocp.model.native import save_model  # noqa: E402
from ocp.model.osim import import_osim  # noqa: E402

OSIM = ROOT.parent / "shared" / "data" / "opensim-models" / "models" / "gait2392_simbody.osim"
COMMIT = "20a888b9655e73fb84963d6e03eee3752cf6074b"

HEADER = f"""\
ocp default body model: OpenSim gait2392 (3DGaitModel2392), 12 bodies, 23 coordinates, 92 Thelen2003Muscle.
Imported unchanged by tools/make_default_model.py from opensim-models commit {COMMIT},
Models/Gait2392_Simbody/gait2392_thelen2003muscle.osim (installed by OpenSim as gait2392_simbody.osim).
Sources of the numbers:
- Delp S.L., Loan J.P., Hoy M.G., Zajac F.E., Topp E.L., Rosen J.M. (1990) An interactive graphics-based model of the lower extremity to study orthopaedic surgical procedures. IEEE Transactions on Biomedical Engineering 37(8):757-767 (lower-extremity joints and the 43 muscles per leg).
- Anderson F.C., Pandy M.G. (1999) A dynamic optimization solution for vertical jumping in three dimensions. Computer Methods in Biomechanics and Biomedical Engineering 2:201-231; Anderson F.C., Pandy M.G. (2001) Dynamic optimization of human walking. Journal of Biomechanical Engineering 123:381-390 (low-back joint, the 3 lumbar muscle pairs, anthropometry).
- Yamaguchi G.T., Zajac F.E. (1989) A planar model of the knee joint to characterize the knee extensor mechanism. Journal of Biomechanics 22:1-10 (knee kinematics).
- Thelen D.G. (2003) Adjustment of muscle mechanics model parameters to simulate dynamic contractions in older adults. Journal of Biomechanical Engineering 125:70-77 (muscle model).
- OpenSim gait2392 model, Creative Commons Attribution 3.0 (CC BY 3.0); credit text from the file follows.
Foot contact points: ocp defaults placed from the model's foot geometry (ocp.model.contacts)."""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--osim", type=Path, default=OSIM, help="gait2392_simbody.osim")
    ap.add_argument("--out", type=Path, default=ROOT / "models" / "default.json")
    args = ap.parse_args(argv)
    model = import_osim(args.osim)
    credits = [line for line in model.source.split("\n")
               if line.startswith(("Credits:", "Publications:"))]
    model = dataclasses.replace(model, source="\n".join([HEADER, *credits]))
    save_model(model, args.out)
    print(f"{args.out}: {len(model.bodies)} bodies, {len(model.coordinates)} coordinates, "
          f"{len(model.muscles)} muscles, {len(model.contact_points)} contact points, "
          f"{model.total_mass:.4f} kg")
    return 0


if __name__ == "__main__":
    sys.exit(main())
