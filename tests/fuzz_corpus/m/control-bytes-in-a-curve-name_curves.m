nCurves
1
curve[31m1
3
0 0 5 0 5 5
