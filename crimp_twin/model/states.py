# Copyright 2026 crimp_twin contributors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Named indices of the state, input, output and packed-parameter vectors.

The eleven states are those of Eq. 17 of the paper, in its order; three auxiliary
quadratures (electrical energy, the pack's charge and the integral of its current
squared) are appended so that they are integrated with the same accuracy as the
dynamics.  They do not feed back into the model within a step; the pack (pack.py) reads
the two charge integrals at each electronics sample.
"""

from enum import IntEnum


class S(IntEnum):
    """State vector x (Eq. 17, x_1 ... x_11, zero-based here) plus the energy integral."""

    I_F = 0       # field current i_f [A]
    THETA_M = 1   # motor angle theta_m [rad]
    OMEGA_M = 2   # motor speed omega_m [rad/s]
    P_PUMP = 3    # pump chamber pressure p_p, gauge [Pa]
    XB_IN = 4     # inlet ball lift x_bi (0 = seated, + = open) [m]
    VB_IN = 5     # inlet ball velocity [m/s]
    XB_OUT = 6    # outlet ball lift x_bo [m]
    VB_OUT = 7    # outlet ball velocity [m/s]
    P_CYL = 8     # cylinder pressure p_c, gauge [Pa]
    X_RAM = 9     # ram position x_r (0 = retracted) [m]
    V_RAM = 10    # ram velocity [m/s]
    ENERGY = 11   # electrical energy drawn, integral of V * i dt [J] (auxiliary)
    CHARGE = 12   # charge drawn from the pack, integral of i dt [A s] (auxiliary; 0 unless
    #               the physical current is on, P.PHYS_I)
    CHARGE_SQ = 13  # integral of i^2 dt [A^2 s] (auxiliary, as CHARGE): the pack's I^2 R


N_STATES = 14
N_PHYSICAL_STATES = 11


class U(IntEnum):
    """Input vector u of the right-hand side (piecewise constant)."""

    MOTOR_ON = 0  # 1 when the electronics drive the motor, else 0
    VOLTAGE = 1   # the voltage input [V]: the ideal source's behind the lumped R_f, a
    #               pack's EMF behind R_SRC, or a terminal voltage (docs/model.md)
    RETURN = 2    # 1 when the return (release) valve is open, else 0
    # Only in the integrator's copy of u (integrator.advance): the valve regions it locks
    # over a step (check_valve.SEATED, FREE, AT_STOP); without them rhs_jac takes the
    # regions of the state.
    REGION_IN = 3
    REGION_OUT = 4


N_INPUTS = 3


class Y(IntEnum):
    """Derived outputs computed from (x, u) at each output sample."""

    CURRENT = 0         # motor current, Eq. 5/21, 0 A when the motor is off [A]
    POWER = 1           # electrical power V * i [W]
    RAM_FORCE = 2       # force of the ram on the application, F_A(x_r) [N]
    MOTOR_TORQUE = 3    # electromagnetic torque K_T i_f [N m]
    LOAD_TORQUE = 4     # load torque on the motor T_L (Eq. 7) [N m]
    CAM_TORQUE = 5      # cam shaft torque T_s (Eq. 10) [N m]
    Q_INLET = 6         # inlet check-valve flow into the pump [m^3/s]
    Q_OUTLET = 7        # outlet check-valve flow into the cylinder [m^3/s]
    Q_RETURN = 8        # return-valve flow, cylinder to reservoir [m^3/s]
    PISTON_POS = 9      # pump piston position x_p (Eq. 9) [m]
    BETA_PUMP = 10      # effective bulk modulus in the pump chamber [Pa]
    BETA_CYL = 11       # effective bulk modulus in the cylinder [Pa]
    P_GEAR_LOSS = 12    # power lost in the gear train [W]
    P_PISTON_LOSS = 13  # power lost in viscous piston damping c_p xdot_p^2 [W]
    P_RAM_LOSS = 14     # power lost in ram damping c_r v^2 [W]
    P_LOAD = 15         # power delivered to the application F_A v [W]
    P_SHAFT = 16        # mechanical power the motor delivers, T_L omega [W]
    P_MOTOR_LOSS = 17   # power lost in motor damping c_m omega^2 [W]
    P_SEAL_LOSS = 18    # power lost in piston seal friction [W]
    P_LEAK_LOSS = 19    # power lost in leakage past the piston, Q_leak (p_p - p_OR) [W]
    Q_LEAK = 20         # leakage past the piston, chamber to reservoir [m^3/s]
    # the rest of the energy budget (crimp.energy_budget): with the powers above they sum
    # to the electrical power V i at every instant
    P_THROTTLE = 21     # valve throttling: inlet, outlet and return valve, Q dp [W]
    P_COMP_PUMP = 22    # oil compression in the pump chamber, p_p V_p / beta dp_p/dt [W]
    P_COMP_CYL = 23     # oil compression in the cylinder, p_c V_c / beta dp_c/dt [W]
    P_PISTON_INERTIA = 24  # piston inertia term of Eq. 10, m_p e omega_s^2 cos xdot_p [W]
    P_SLIP = 25         # hydraulic power the as-computed slip leaves off the cam torque [W]
    P_STOP = 26         # power the ram end stops deliver, (F_rear - F_front) v_r [W]
    P_RESERVOIR = 27    # reservoir pressure's share, p_OR (Q_leak + Q_ret - Q_in) [W]
    P_NO_LOAD = 28      # no-load draw of motor and drive, V i_o while on (Eq. 5) [W];
    #                     with the physical current the drive's own draw, V_t i_d
    TERMINAL_V = 29     # voltage at the tool's terminals, V - R_src i [V] (= V when ideal)
    Q_RELIEF = 30       # relief-valve flow, cylinder to reservoir [m^3/s] (0 while closed)


N_OUTPUTS = 31


class E(IntEnum):
    """Electronics (sensor and cutoff) state carried between samples."""

    SAMPLE = 0       # index of the next sensor sample
    LATCHED = 1      # 1 while the cutoff latch is set
    SENSOR = 2       # last sensor reading, gauge [Pa]
    MOTOR_ON = 3     # motor drive decided at the last sample
    CUTOFF_T = 4     # time of the first cutoff since the last reset [s], -1 if none
    TRIGGER = 5      # trigger level seen at the last sample
    TRIGGER_T = 6    # time of the last trigger press [s], -1 if none
    # under-voltage cutoff of the pack (pack.py): any cell below P.UV_CUT under load for
    # P.UV_DEBOUNCE ends the drive until the trigger is released, as the pressure cutoff
    UV_SINCE = 7     # time the lowest cell first read below the cutoff [s], -1 if not
    UV_LATCHED = 8   # 1 while the under-voltage latch is set
    UV_CUTOFF_T = 9  # time of the first under-voltage cutoff since the last press, -1
    RAW_PRESS_T = 10  # time the trigger's contacts were last closed (before any bounce) [s]


N_ELECTRONICS = 11


class P(IntEnum):
    """Packed parameter vector used by the compiled kernels (see params.pack)."""

    # motor (Eqs. 3-5)
    L_F = 0
    R_F = 1
    K_B = 2
    K_T = 3
    I_M = 4
    C_M = 5
    C_IS = 6
    I_O = 7
    # 8: unused
    # gear train (Eqs. 6-7)
    R_GT = 9
    K_GEAR = 10      # 1/eta - 1
    T_EPS = 11       # torque smoothing for |T_s| [N m]
    # pump (Eqs. 8-10)
    ECC = 12
    A_P = 13
    M_P = 14
    C_P = 15
    V_PO = 16
    # fluid (Eqs. 2, 11)
    RHO = 17
    BETA_L = 18
    ALPHA = 19
    N_POLY = 20
    P_ATM = 21
    C_D = 22
    P_CR = 23
    P_MIN = 24
    P_OR = 25
    SQ2RHO = 26
    # cylinder (Eqs. 15-16)
    A_R = 27
    M_R = 28
    C_R = 29
    K_R = 30
    X_RO = 31
    V_CO = 32
    STROKE = 33
    K_STOP = 34
    C_STOP = 35
    D_STOP = 36
    A_RET = 37
    # load F_A(x_r)
    LD_KIND = 38
    LD_XC = 39
    LD_F = 40
    LD_TRAVEL = 41
    LD_EXP = 42
    LD_SMOOTH = 43
    LD_NTAB = 44
    # electronics
    SENS_RANGE = 45
    SENS_STEP = 46
    SENS_NOISE = 47
    SENS_SEED = 48
    T_SAMPLE = 49
    P_CUT = 50
    # check valves: two blocks of VALVE_SIZE starting at VALVE_IN and VALVE_OUT
    VALVE_IN = 51
    VALVE_OUT = 51 + 13
    LD_TAB_X = 51 + 26
    LD_TAB_F = 51 + 26 + 32
    # test-bench configuration (bench.py); all zero for the tool itself
    B_BRAKE = 51 + 26 + 64      # brake torque on the motor shaft [N m]
    B_CAM_OFF = 51 + 26 + 65    # 1: gear train disengaged, the piston stands still
    B_FIX_OMEGA = 51 + 26 + 66  # 1: motor speed held by a drive (speed state frozen)
    B_HOLD_PC = 51 + 26 + 67    # 1: cylinder pressure held by an ideal relief valve
    B_LOCK_RAM = 51 + 26 + 68   # 1: ram clamped (closed test volume)
    B_COAST = 51 + 26 + 69      # 1: motor off = winding open (coasting), not shorted
    B_NO_VALVES = 51 + 26 + 70  # 1: both check valves blocked (closed pump volume)
    # pump losses (pump.py): piston seal friction and leakage past the piston
    F_SEAL_C = 51 + 26 + 71     # Coulomb seal friction f_c pi d_pp [N]
    F_SEAL_P = 51 + 26 + 72     # pressure-proportional seal friction f_p pi d_pp [m^2]
    V_SEAL = 51 + 26 + 73       # friction smoothing velocity [m/s]
    G_LEAK = 51 + 26 + 74       # leakage conductance past the piston g pi d_pp [m^3/(Pa s)]
    I_EPS = 51 + 26 + 75        # smoothing of the drive's positive part of T_L [N m]
    # reading of the design study (reading.py); zero for the tool itself
    SLIP_CAM_AREA = 51 + 26 + 76  # as-computed: piston area of the cam torque's pressure
    #                               term [m^2]; 0 = the piston's own area A_P (the tool)
    # the source and the current (pack.py); all zero for the ideal source and Eq. 5
    PHYS_I = 51 + 26 + 77       # 1: the pack's current is the physical one, i_f + i_d while
    #                             on (and U.VOLTAGE the source EMF behind R_SRC); 0: Eq. 5
    I_DRIVE = 51 + 26 + 78      # the electronics' and drive's own draw while on, i_d [A]
    R_SRC = 51 + 26 + 79        # source resistance behind U.VOLTAGE this sample [ohm]; the
    #                             driver sets it from the pack at each sample (0: ideal)
    PACK_ON = 51 + 26 + 80      # 1: the driver steps the pack (pack.sample) each sample
    UV_CUT = 51 + 26 + 81       # under-voltage cutoff, per cell under load [V]; 0: none
    UV_DEBOUNCE = 51 + 26 + 82  # how long a cell stays below it before the cutoff [s]
    PK = 51 + 26 + 83           # first entry of the pack block (pack.K offsets)


class V(IntEnum):
    """Offsets inside one check-valve block of the packed parameters."""

    R_B = 0        # ball radius [m]
    R_V = 1        # seat orifice radius [m]
    Z0 = 2         # ball-centre height above the seat edge when seated [m]
    M_B = 3        # ball mass [kg]
    C_B = 4        # ball damping [N s/m]
    K_CV = 5       # spring rate [N/m]
    X_CV = 6       # spring preload length [m]
    X_MAX = 7      # lift stop [m]
    A_LEAK = 8     # leakage area when seated [m^2]
    A_ORIF = 9     # orifice area cap [m^2]
    APB_SEAT = 10  # pressure area of a seated ball, pi r_v^2 [m^2]
    APB_STOP = 11  # pressure area of a ball on its lift stop (Eq. 14 at x_max) [m^2]
    # 12: unused (the penalty contact's smoothing until issue 22)


VALVE_SIZE = 13
MAX_TABLE = 32
MAX_CELLS = 15      # 5S3P, the largest M18 pack (HD12.0)
MAX_OCV = 32        # points of a cell's OCV and R0 tables


class K(IntEnum):
    """Offsets inside the pack block of the packed parameters (from P.PK, see pack.py)."""

    N_SER = 0       # cells in series (5 for an M18 pack)
    N_PAR = 1       # cells in parallel in each series group
    R_CONTACT = 2   # contact, fuse-link, FET and wiring resistance of pack and tool [ohm]
    T_CELL = 3      # cell temperature [K] (isothermal: the pack's thermal model is open)
    T_REF = 4       # reference temperature of the tables [K]
    EA_R0 = 5       # Arrhenius activation temperature E_a / R of R0 [K]
    EA_R1 = 6       # the same for R1 [K]
    R1 = 7          # RC pair resistance at T_REF [ohm]
    TAU1 = 8        # RC pair time constant R1 C1 [s] (C1 scales inversely with R1)
    DOCV_DT = 9     # OCV temperature coefficient [V/K]
    N_TAB = 10      # points of the OCV and R0 tables
    TAB_SOC = 11                        # SoC grid, increasing [1]
    TAB_OCV = 11 + MAX_OCV              # open-circuit voltage at T_REF [V]
    TAB_R0 = 11 + 2 * MAX_OCV           # series resistance at T_REF [ohm]
    CAP = 11 + 3 * MAX_OCV              # capacity of each cell [A s], series-major
    RF = 11 + 3 * MAX_OCV + MAX_CELLS   # resistance factor of each cell (1 = nominal)


N_PACK = int(K.RF) + MAX_CELLS


class PS(IntEnum):
    """Pack state carried between samples (pack.py): per-cell blocks of MAX_CELLS."""

    SOC = 0                     # state of charge of each cell [1]
    V1 = MAX_CELLS              # RC pair voltage of each cell [V]
    CELL_V = 2 * MAX_CELLS      # terminal voltage of each cell at the last sample [V]
    CELL_I = 3 * MAX_CELLS      # current of each cell at the last sample [A]
    LAST_Q = 4 * MAX_CELLS      # S.CHARGE at the last sample [A s]
    LAST_Q2 = 4 * MAX_CELLS + 1  # S.CHARGE_SQ at the last sample [A^2 s]
    EMF = 4 * MAX_CELLS + 2     # pack EMF behind R_EFF (cells' OCV less their RC) [V]
    R_EFF = 4 * MAX_CELLS + 3   # pack resistance, cells' R0 and contacts [ohm]
    V_MIN = 4 * MAX_CELLS + 4   # lowest cell terminal voltage at the last sample [V]
    CHEM_J = 4 * MAX_CELLS + 5  # chemical energy drawn, sum OCV q [J]
    HEAT_R0_J = 4 * MAX_CELLS + 6  # heat in the cells' R0 [J]
    HEAT_RC_J = 4 * MAX_CELLS + 7  # heat in the RC pairs, v1^2 / R1 [J]
    HEAT_CONTACT_J = 4 * MAX_CELLS + 8  # heat in contacts, FETs and wiring [J]
    RC_IN_J = 4 * MAX_CELLS + 9  # energy the RC pairs took in, sum v1 q [J]
    STORED0_J = 4 * MAX_CELLS + 10  # energy stored in the RC pairs at the start [J]


N_PACK_STATE = int(PS.STORED0_J) + 1
_F0 = int(P.PK) + N_PACK
MAX_FAULT_ACTIONS = 16
FAULT_ACTION_SIZE = 6


class F(IntEnum):
    """
    Packed parameters after the pack block: the relief valve and what faults change.

    Every entry but the relief valve's own three is zero for a healthy tool, so that a
    vector packed without them is a healthy tool.  The fault table (faults.py) holds one
    row of FA offsets per action; ``faults.apply`` rewrites its targets at each sample.
    """

    REL_CRACK = _F0          # relief valve cracking pressure, gauge [Pa]
    REL_FULL = _F0 + 1       # pressure at which it is fully open, gauge [Pa]
    REL_AREA = _F0 + 2       # its flow area fully open [m^2]; 0: no relief valve
    REL_LEAK = _F0 + 3       # fault: leak area past its seat [m^2]
    REL_STUCK = _F0 + 4      # fault: 1 while stuck at REL_STUCK_OPEN, whatever p_c
    REL_STUCK_OPEN = _F0 + 5  # fault: opening it is stuck at, 0 shut ... 1 open [1]
    RET_LEAK = _F0 + 6       # fault: return valve leak area while closed [m^2]
    RET_STUCK = _F0 + 7      # fault: 1 while the return valve is stuck at RET_STUCK_OPEN
    RET_STUCK_OPEN = _F0 + 8  # fault: its stuck opening, 0 shut ... 1 open [1]
    SENS_OFF = _F0 + 9       # fault: 1 while the sensor gives no reading (NaN)
    SENS_STUCK = _F0 + 10    # fault: 1 while the sensor reads SENS_STUCK_PA
    SENS_STUCK_PA = _F0 + 11  # fault: the reading it is stuck at, gauge [Pa]
    SENS_OFFSET = _F0 + 12   # fault: offset added to the reading [Pa]
    SENS_GAIN = _F0 + 13     # fault: gain error, reading = (1 + gain) p_c [1]
    TRIG_BOUNCE = _F0 + 14   # fault: trigger contact bounce after each press [s]
    N_ACT = _F0 + 15         # fault actions in the table
    ACT = _F0 + 16           # first row of the fault table (FA offsets)


class FA(IntEnum):
    """Offsets inside one row of the fault table (faults.py)."""

    TARGET = 0     # index into the packed parameters it changes
    OP = 1         # faults.OP_ADD, OP_SCALE, OP_SET or OP_RATE
    VALUE = 2      # the change at full level (its unit is the target's)
    ONSET = 3      # time it begins [s]
    RAMP = 4       # time from onset to full level [s]; 0: a step
    BASE = 5       # the target's healthy value, restored before the actions apply


N_PARAMS = int(F.ACT) + MAX_FAULT_ACTIONS * FAULT_ACTION_SIZE
assert int(P.LD_TAB_F) + MAX_TABLE <= int(P.B_BRAKE)

LOAD_NONE = 0
LOAD_POWER_LAW = 1
LOAD_TABLE = 2
