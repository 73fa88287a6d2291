/PROG  SEAMPATH
/ATTR
OWNER		= MNEDITOR;
COMMENT		= "seampilot path";
PROG_SIZE	= 0;
CREATE		= DATE 26-12-13  TIME 15:20:00;
MODIFIED	= DATE 26-12-13  TIME 15:20:00;
FILE_NAME	= ;
VERSION		= 0;
LINE_COUNT	= 24;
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
   1:  !seampilot path: 3 locations, ;
   2:  !10.031 mm along the seam ;
   3:  !taught 2026-12-13T15:20:00Z on ;
   4:  !cell paper, method best, step ;
   5:  !5.000 mm ;
   6:  !tool sensor : TCP = flange : ;
   7:  !trans(12.4375, -3.2500, ;
   8:  !215.0625, 30.0000, 40.0000, ;
   9:  !-60.0000) (V+ Z-Y-Z, mm, deg) ;
  10:  !note: straight seam, golden ;
  11:  !example ;
  12:  !FANUC W,P,R: R = ;
  13:  !Rz(R)*Ry(P)*Rx(W), mm, deg, ;
  14:  !rounded to 0.001 ;
  15:  !sets UTOOL[1] through PR[100] ;
  16:  !from P[4], CONFIG N U T, 0, 0, 0 ;
  17:  !is assumed: check it at P[1] ;
  18:  PR[100]=P[4]    ;
  19:  UTOOL[1]=PR[100] ;
  20:  UFRAME_NUM=0 ;
  21:  UTOOL_NUM=1 ;
  22:J P[1] 10% FINE    ;
  23:L P[2] 50mm/sec FINE    ;
  24:L P[3] 50mm/sec FINE    ;
/POS
P[1]{
   GP1:
	UF : 0, UT : 1,		CONFIG : 'N U T, 0, 0, 0',
	X =   600.000  mm,	Y =   -20.000  mm,	Z =  -480.000  mm,
	W =   180.000 deg,	P =    30.000 deg,	R =   -90.000 deg
};
P[2]{
   GP1:
	UF : 0, UT : 1,		CONFIG : 'N U T, 0, 0, 0',
	X =   600.250  mm,	Y =   -15.000  mm,	Z =  -480.125  mm,
	W =  -178.857 deg,	P =    29.730 deg,	R =   -86.197 deg
};
P[3]{
   GP1:
	UF : 0, UT : 1,		CONFIG : 'N U T, 0, 0, 0',
	X =   600.750  mm,	Y =   -10.000  mm,	Z =  -480.500  mm,
	W =  -177.647 deg,	P =    30.418 deg,	R =   -82.360 deg
};
P[4]{
   GP1:
	UF : 0, UT : 1,		CONFIG : 'N U T, 0, 0, 0',
	X =    12.438  mm,	Y =    -3.250  mm,	Z =   215.062  mm,
	W =   -36.005 deg,	P =    18.747 deg,	R =   -36.141 deg
};
/END
