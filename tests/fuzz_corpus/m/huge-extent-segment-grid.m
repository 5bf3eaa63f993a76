% header
boundaryCurve{1} = [0, 0; ... continued
 10, 0; 3.4e38, 10; ]; L % trailing
boundaryCurve{2} = [0, 5; 5, 5; ];
openCurve = [true, false];
