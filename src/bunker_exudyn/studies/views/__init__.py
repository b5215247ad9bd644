"""What a reader looks at: plots laid out like the paper's figures, the animation, the 3-D scene
(and its VTK rendering, the ``vtk`` extra) and the HTML report."""
