"""``python -m posenet_lab.vio``: see :mod:`posenet_lab.vio.run`."""

from .run import main

if __name__ == "__main__":
    main()
