"""mpfem: the multi-particle finite element method for powder die compaction."""

__version__ = "0.1.0"
