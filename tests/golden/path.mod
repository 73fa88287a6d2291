MODULE SeamPath
  ! seampilot path: 3 locations, 10.031 mm along the seam
  ! taught 2026-12-13T15:20:00Z on cell paper, method best, step 5.000 mm
  ! tool "sensor": TCP = flange : trans(12.4375, -3.2500, 215.0625, 30.0000, 40.0000, -60.0000) (V+ Z-Y-Z, mm, deg)
  ! note: straight seam, golden example
  ! RAPID orient [q1,q2,q3,q4] = quaternion [w,x,y,z] (scalar first), mm
  ! rounded to 0.001 mm and 0.000001 per quaternion component
  ! LOAD NOT KNOWN to seampilot: tool0's minimal load is written here.
  ! Set mass (kg) and centre of gravity (mm) - or run LoadIdentify - before use.
  PERS tooldata tSensor:=[TRUE,[[12.438,-3.250,215.062],[0.907673,-0.241845,0.241845,-0.243210]],[0.001,[0,0,0.001],[1,0,0,0],0,0,0]];
  CONST speeddata vSeam:=[50.0,500,5000,1000];
  CONST robtarget pSeam{3}:=[
    [[600.000,-20.000,-480.000],[0.183013,-0.683013,0.683013,0.183013],[0,0,0,0],[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]],
    [[600.250,-15.000,-480.125],[0.182312,-0.703962,0.662221,0.180728],[0,0,0,0],[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]],
    [[600.750,-10.000,-480.500],[0.187607,-0.722583,0.639287,0.184361],[0,0,0,0],[9E+09,9E+09,9E+09,9E+09,9E+09,9E+09]]];
  PROC RunSeamPath()
    ConfJ\Off;
    ConfL\Off;
    MoveJ pSeam{1},vSeam,fine,tSensor\WObj:=wobj0;
    FOR i FROM 2 TO 3 DO
      MoveL pSeam{i},vSeam,fine,tSensor\WObj:=wobj0;
    ENDFOR
    ConfJ\On;
    ConfL\On;
  ENDPROC
ENDMODULE
