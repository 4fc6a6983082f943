"""Input and output: problem files, built-in examples, plan outputs and reading them back."""
