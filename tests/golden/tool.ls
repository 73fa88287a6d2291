/PROG  SETUT1
/ATTR
OWNER		= MNEDITOR;
COMMENT		= "seampilot tool";
PROG_SIZE	= 0;
CREATE		= DATE 26-12-13  TIME 14:05:09;
MODIFIED	= DATE 26-12-13  TIME 14:05:09;
FILE_NAME	= ;
VERSION		= 0;
LINE_COUNT	= 21;
MEMORY_SIZE	= 0;
PROTECT		= READ_WRITE;
TCD:  STACK_SIZE	= 0,
      TASK_PRIORITY	= 50,
      TIME_SLICE	= 0,
      BUSY_LAMP_OFF	= 0,
      ABORT_REQUEST	= 0,
      PAUSE_REQUEST	= 0;
DEFAULT_GROUP	= 1,*,*,*,*;
CONTROL_CODE	= 00000000 00000000;
/MN
   1:  !seampilot tool sensor calibrated ;
   2:  !2026-12-13 (seam sensor) ;
   3:  !TCP = flange : trans(12.4375, ;
   4:  !-3.2500, 215.0625, 30.0000, ;
   5:  !40.0000, -60.0000) (V+ Z-Y-Z, ;
   6:  !mm, deg) ;
   7:  !calibrated by sensor-tcp/best on ;
   8:  !2026-12-13T14:05:09Z, cell paper ;
   9:  !predicted 1-sigma 23.1 / 38.4 / ;
  10:  !39.0 um along tool x / y / z ;
  11:  !started from the assumed tool ;
  12:  !trans(12.0000, -3.0000, ;
  13:  !215.5000, 30.0000, 40.0000, ;
  14:  !-60.0000) ;
  15:  !FANUC W,P,R: R = ;
  16:  !Rz(R)*Ry(P)*Rx(W), mm, deg, ;
  17:  !rounded to 0.001 ;
  18:  !sets UTOOL[1] through PR[100], ;
  19:  !select it with UTOOL_NUM=1 ;
  20:  PR[100]=P[1]    ;
  21:  UTOOL[1]=PR[100] ;
/POS
P[1]{
   GP1:
	UF : 0, UT : 1,		CONFIG : 'N U T, 0, 0, 0',
	X =    12.438  mm,	Y =    -3.250  mm,	Z =   215.062  mm,
	W =   -36.005 deg,	P =    18.747 deg,	R =   -36.141 deg
};
/END
