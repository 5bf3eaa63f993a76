nCurves
0000
