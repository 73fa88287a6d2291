MODULE SpTool
  ! seampilot tool "sensor calibrated 2026-12-13" (seam sensor)
  ! TCP = flange : trans(12.4375, -3.2500, 215.0625, 30.0000, 40.0000, -60.0000) (V+ Z-Y-Z, mm, deg)
  ! calibrated by sensor-tcp/best on 2026-12-13T14:05:09Z, cell paper
  ! predicted 1-sigma 23.1 / 38.4 / 39.0 um along tool x / y / z
  ! started from the assumed tool trans(12.0000, -3.0000, 215.5000, 30.0000, 40.0000, -60.0000)
  ! RAPID orient [q1,q2,q3,q4] = quaternion [w,x,y,z] (scalar first), mm
  ! rounded to 0.001 mm and 0.000001 per quaternion component
  ! LOAD NOT KNOWN to seampilot: tool0's minimal load is written here.
  ! Set mass (kg) and centre of gravity (mm) - or run LoadIdentify - before use.
  PERS tooldata tSensor_calibrated_2026_12_13:=[TRUE,[[12.438,-3.250,215.062],[0.907673,-0.241845,0.241845,-0.243210]],[0.001,[0,0,0.001],[1,0,0,0],0,0,0]];
ENDMODULE
