"""The paper's method of polynomial transformations: truncated power series, Taylor series
in t, Poincaré–Dulac normal forms and their analysis of a robot."""
