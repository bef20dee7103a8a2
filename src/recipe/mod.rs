//! Cooking on top of `pddl`: the ten cooking functions, the function-sequence text
//! format, the compiler from functions to planning goals (with the default and end
//! conditions), step-by-step and whole-recipe planning, and the offline converter.
