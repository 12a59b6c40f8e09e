"""Visualisation: the WebGL viewer (:mod:`kinelab.viz.webgl`)."""
