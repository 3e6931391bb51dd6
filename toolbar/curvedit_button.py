#! python3
# r: curvedit-rhino
"""CURVED.IT for Rhino 8: pick edge curve, fold curve, edge curve; give divisions and angle.

Runs the same prompt sequence and core as `curvedit fold`, through Rhino's own
prompts, and adds the folded rows and columns on the layer CURVED.IT in one
undo record. Escape at any prompt cancels; nothing is added.
"""
import rhinoscriptsyntax as rs
import scriptcontext as sc

from curvedit_rhino.rhino_button import run_button

if __name__ == "__main__":
    run_button(rs, sc)
