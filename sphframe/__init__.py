"""sphframe: plugin-based weakly compressible SPH for sloshing and free-surface flows."""
import os

# A run holds its own lock on its folder (sphframe/run_folder.py), so HDF5's file lock is turned off: with
# it, nobody could open sim.nc while the run writes it. HDF5 reads this when netCDF4 loads it, so it is set
# before anything imports netCDF4; an explicit HDF5_USE_FILE_LOCKING in the environment wins.
os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")

__version__ = "0.1.0"
