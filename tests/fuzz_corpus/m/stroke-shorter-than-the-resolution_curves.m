nCurves
2
curve1
3
0 0 5 0 5 5
curve2
2
0 1 1e-320 1
