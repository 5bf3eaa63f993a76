% found by pyfuzz: a huge curve index made the reader allocate 2^31 curves (abort)
boundaryCurve{2147483647} = [0, 0; 10, 0; 10, 10; ];
boundaryCurve{2} = [0, 5; 5, 5; 5, 20; ];
openCurve = [true false];
