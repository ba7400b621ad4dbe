"""The codes by which the compiled point functions (membrane_kernels.law_derivatives) know a built-in
membrane law (membrane.py's laws carry them); a module of their own so that neither imports the other."""

HENCKY_CODE, SVK_CODE, NEO_HOOKEAN_CODE = 1, 2, 3
