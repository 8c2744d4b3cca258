//! Design of experiments: designs, least squares, ANOVA and desirability.
