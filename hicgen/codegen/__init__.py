"""Code generation: casadi C of the derived law + jinja2-rendered runtime + manifest."""
