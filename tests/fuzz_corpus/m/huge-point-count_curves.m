nCurves
1
curve1
10000000000
0 0 1 1
