#!/usr/bin/env python
"""Generate the URDF files of the robots used by torchpi2 (:mod:`torchpi2.study.make_urdf`).

python scripts/make_urdf.py planar-arm --dof 10            # writes urdf/planar_arm_10.urdf
python scripts/make_urdf.py planar-arm --dof 3 --out /tmp/arm.urdf
python scripts/make_urdf.py planar-arm --dof 50 --out -     # print to stdout
python scripts/make_urdf.py panda-like                     # writes urdf/panda_like_7.urdf
"""

import sys

from torchpi2.study.make_urdf import main

if __name__ == "__main__":
    sys.exit(main())
