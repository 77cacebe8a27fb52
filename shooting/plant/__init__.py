"""The plant: structures with their nonlinear elements (``model`` writes the parameter arrays,
``_layout`` names their offsets, ``_elements`` holds the element laws, ``_structure`` and
``_shaker_kernels`` are the numba kernels),
the structure on a shaker (``shaker``) and the distance of a state from repeating itself
(``distance``). Imports only ``shooting.engine`` (and ``systems``)."""
