"""The robot: its file (spec), both engines' models, frames by role, contacts, the state mapping."""
