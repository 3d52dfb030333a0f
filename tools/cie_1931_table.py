#!/usr/bin/env python3
"""Prints the CIE 1931 2° colour-matching functions at 5 nm steps, 360–830 nm, as the Rust table
in `src/light/blackbody.rs`, and blackbody chromaticities from colour-science's own routines (the
independent reference values that `blackbody.rs`'s tests compare against).

    pip install colour-science numpy && python3 tools/cie_1931_table.py

The table is the CIE standard observer (CIE 015:2018), as colour-science ships it.
"""
import warnings

warnings.filterwarnings("ignore")
import colour  # noqa: E402
import numpy as np  # noqa: E402

cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
print("/// CIE 1931 2° x̄, ȳ, z̄ at 360, 365, …, 830 nm (95 rows).")
print("const CMF: [[f64; 3]; 95] = [")
for nm in range(360, 831, 5):
    x, y, z = cmfs[nm]
    print(f"    [{x:.6e}, {y:.6e}, {z:.6e}],")
print("];")
shape = colour.SpectralShape(360, 830, 1)
for kelvin in (1000, 2000, 3200, 5000, 6504, 10000, 40000):
    sd = colour.sd_blackbody(kelvin, shape)
    xyz = colour.sd_to_XYZ(sd, cmfs.copy().align(shape), method="Integration")
    x, y = xyz[0] / xyz.sum(), xyz[1] / xyz.sum()
    print(f"// {kelvin} K: x = {x:.5f}, y = {y:.5f}")
