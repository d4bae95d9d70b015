"""Vibration: flexible struts, linear models, modes, FRFs and decentralised active damping (issue 17)."""
