<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="DieCushionPlant" instantiationToken="{0db58189-b6ab-44c9-8ca2-640f93f655b8}" description="Pump-controlled hydraulic die cushion: servo motor and drive, 9-piston pump with ripple and leakage, cylinder with Stribeck friction, relief and check valves, sensor noise" author="die-cushion-fmu developers" version="0.1.0" generationTool="die-cushion fmi3 export layer 0.1.0" generationDateAndTime="2026-12-14T00:00:00Z" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="DieCushionPlant" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>
  <UnitDefinitions>
    <Unit name="rpm">
      <BaseUnit s="-1" rad="1" factor="0.10471975511965977"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="bar">
      <BaseUnit kg="1" m="-1" s="-2" factor="100000.0"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="A">
      <BaseUnit A="1"/>
    </Unit>
    <Unit name="L/min">
      <BaseUnit m="3" s="-1" factor="1.6666666666666667e-5"/>
    </Unit>
    <Unit name="W">
      <BaseUnit kg="1" m="2" s="-3"/>
    </Unit>
    <Unit name="J">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="Hz">
      <BaseUnit s="-1" rad="1" factor="6.283185307179586"/>
    </Unit>
    <Unit name="deg">
      <BaseUnit rad="1" factor="0.017453292519943295"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="m2">
      <BaseUnit m="2"/>
    </Unit>
    <Unit name="m3">
      <BaseUnit m="3"/>
    </Unit>
    <Unit name="Pa">
      <BaseUnit kg="1" m="-1" s="-2"/>
    </Unit>
    <Unit name="m3/(s.Pa)">
      <BaseUnit kg="-1" m="4" s="1"/>
    </Unit>
    <Unit name="cm3">
      <BaseUnit m="3" factor="1e-6"/>
    </Unit>
    <Unit name="Wb">
      <BaseUnit kg="1" m="2" s="-2" A="-1"/>
    </Unit>
    <Unit name="Ohm">
      <BaseUnit kg="1" m="2" s="-3" A="-2"/>
    </Unit>
    <Unit name="H">
      <BaseUnit kg="1" m="2" s="-2" A="-2"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="N.m.s/rad">
      <BaseUnit kg="1" m="2" s="-1" rad="-1"/>
    </Unit>
    <Unit name="V">
      <BaseUnit kg="1" m="2" s="-3" A="-1"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="N/m">
      <BaseUnit kg="1" s="-2"/>
    </Unit>
    <Unit name="N.s/m">
      <BaseUnit kg="1" s="-1"/>
    </Unit>
    <Unit name="1/min">
      <BaseUnit s="-1" factor="0.016666666666666666"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Mode changes and notable model events"/>
    <Category name="logStatusWarning" description="Warnings: the call went on, but something deserves attention (always reported)"/>
    <Category name="logStatusDiscard" description="Messages returned with fmi2Discard"/>
    <Category name="logStatusError" description="Messages returned with fmi2Error (always reported)"/>
    <Category name="logStatusFatal" description="Messages returned with fmi2Fatal (always reported)"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="3.0" tolerance="0.0001" stepSize="0.001"/>
  <ModelVariables>
    <Float64 name="time" valueReference="83" description="Simulation time" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="pump_speed_cmd" valueReference="0" description="Speed command to the servo drive" causality="input" variability="continuous" unit="rpm" start="0.0"/>
    <Float64 name="slide_velocity" valueReference="1" description="Press slide velocity, downward positive (used when slide_profile = external): with slide_input = 0 the plant integrates it into the slide position, with slide_input = 1 it moves the slide on from press_position within the step" causality="input" variability="continuous" unit="m/s" start="0.0"/>
    <Float64 name="press_position" valueReference="2" description="Press slide position in the cushion&apos;s frame (downward positive, 0 at the cushion&apos;s top), read at each communication point when slide_profile = external and slide_input = 1: x_s = press_position + slide_velocity * (t - t_k) within the step" causality="input" variability="continuous" unit="m" start="0.0"/>
    <Float64 name="pressure" valueReference="3" description="Cushion pressure p_L = p_1 - p_c (true value)" causality="output" variability="continuous" initial="calculated" unit="bar"/>
    <Float64 name="pressure_sensor" valueReference="4" description="Cushion pressure as measured (with sensor noise)" causality="output" variability="continuous" initial="calculated" unit="bar"/>
    <Float64 name="position" valueReference="5" description="Piston position from the top, downward positive (true value)" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="position_sensor" valueReference="6" description="Piston position as measured (with sensor noise)" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="velocity" valueReference="7" description="Piston velocity, downward positive" causality="output" variability="continuous" initial="calculated" unit="m/s"/>
    <Float64 name="cushion_force" valueReference="8" description="Blank-holder force A_p * p_L" causality="output" variability="continuous" initial="calculated" unit="N"/>
    <Float64 name="contact_force" valueReference="9" description="Slide-to-cushion contact force max(0, K delta + c_c d(delta)/dt) for delta = x_s - x_p &gt; 0, else 0 (no tension); 0 = contact lost" causality="output" variability="continuous" initial="calculated" unit="N"/>
    <Float64 name="pump_speed" valueReference="10" description="Actual pump shaft speed" causality="output" variability="continuous" initial="calculated" unit="rpm"/>
    <Float64 name="motor_torque" valueReference="11" description="Servo motor torque K_t * i_q (negative = braking the pump)" causality="output" variability="continuous" initial="calculated" unit="N.m"/>
    <Float64 name="motor_current" valueReference="12" description="Motor q-axis current" causality="output" variability="continuous" initial="calculated" unit="A"/>
    <Float64 name="pump_flow" valueReference="13" description="Pump flow including ripple" causality="output" variability="continuous" initial="calculated" unit="L/min"/>
    <Float64 name="electrical_power" valueReference="14" description="Electrical power 1.5 U_q i_q (negative = regenerating)" causality="output" variability="continuous" initial="calculated" unit="W"/>
    <Float64 name="slide_position" valueReference="15" description="Slide position x_s the plant uses, cushion frame (downward positive, 0 at the cushion&apos;s top)" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="mechanical_work" valueReference="16" description="Work the slide did on the cushion since the start, integral of F_c v_s dt" causality="output" variability="continuous" initial="calculated" unit="J"/>
    <Float64 name="electrical_energy" valueReference="17" description="Electrical energy into the motor since the start, integral of P_el dt (negative = returned to the DC link)" causality="output" variability="continuous" initial="calculated" unit="J"/>
    <Int32 name="slide_profile" valueReference="18" description="Source of the slide velocity (1 = external, 2 = constant, 3 = sine, 4 = crank, 5 = servo, 6 = servo_stroke)" causality="parameter" variability="fixed" initial="exact" min="1" max="6" start="2"/>
    <Float64 name="slide_speed" valueReference="19" description="Slide velocity of the constant profile" causality="parameter" variability="tunable" initial="exact" unit="m/s" start="0.02"/>
    <Float64 name="slide_amplitude" valueReference="20" description="Velocity amplitude of the sine profile" causality="parameter" variability="tunable" initial="exact" unit="m/s" start="0.03"/>
    <Float64 name="slide_frequency" valueReference="21" description="Frequency of the sine profile" causality="parameter" variability="tunable" initial="exact" unit="Hz" min="0.0" start="0.2"/>
    <Float64 name="crank_radius" valueReference="22" description="Crank radius r of the crank profile (slide stroke 2r)" causality="parameter" variability="fixed" initial="exact" unit="m" min="0.0" start="0.15"/>
    <Float64 name="crank_rod_ratio" valueReference="23" description="Crank radius over connecting-rod length, lambda = r/l, in (0, 1)" causality="parameter" variability="fixed" initial="exact" min="0.0" max="1.0" start="0.25"/>
    <Float64 name="crank_speed" valueReference="24" description="Crank speed of the crank profile, strokes per minute" causality="parameter" variability="fixed" initial="exact" unit="rpm" min="0.0" start="3.0"/>
    <Float64 name="crank_start_angle" valueReference="25" description="Crank angle at t = 0 from top dead centre (180 = bottom dead centre); the slide starts initial_gap above the blank holder" causality="parameter" variability="fixed" initial="exact" unit="deg" start="130.0"/>
    <Float64 name="slide_speed_2" valueReference="26" description="Slide velocity of the servo profile after its speed change" causality="parameter" variability="fixed" initial="exact" unit="m/s" start="0.035"/>
    <Float64 name="slide_change_time" valueReference="27" description="Start of the servo profile&apos;s speed change" causality="parameter" variability="fixed" initial="exact" unit="s" start="1.05"/>
    <Float64 name="slide_change_duration" valueReference="28" description="Duration of the servo profile&apos;s cosine speed change (0: a jump)" causality="parameter" variability="fixed" initial="exact" unit="s" min="0.0" start="0.05"/>
    <Float64 name="initial_pressure" valueReference="29" description="Cushion pressure p_L at the start (moving-contact equilibrium when initial_gap = 0, at rest otherwise)" causality="parameter" variability="fixed" initial="exact" unit="bar" min="0.0" max="400.0" start="10.0"/>
    <Float64 name="initial_position" valueReference="30" description="Piston position at the start" causality="parameter" variability="fixed" initial="exact" unit="m" min="0.0" start="0.0"/>
    <Float64 name="initial_gap" valueReference="31" description="Slide start above the blank holder, x_s(0) = x_p(0) - initial_gap; 0: in contact and moving in equilibrium, &gt; 0: the cushion at rest at initial_position with p_L = initial_pressure until the slide arrives (ignored by slide_profile = servo_stroke, which places the slide itself)" causality="parameter" variability="fixed" initial="exact" unit="m" min="0.0" max="2.0" start="0.0"/>
    <Int32 name="slide_input" valueReference="32" description="With slide_profile = external: 0 = velocity (slide_velocity integrated into the position), 1 = position_and_velocity (press_position at each communication point, moved on by slide_velocity within the step, so the slide is where the press says, without drift)" causality="parameter" variability="fixed" initial="exact" min="0" max="1" start="0"/>
    <Float64 name="solver_step" valueReference="33" description="Base RK4 step inside fmi2DoStep; a step across which a drive limit, an end stop or a valve switches is redone in 10 sub-steps, and one across which the contact is made or lost restarts at the located crossing (lower it when raising the drive bandwidths far above their defaults)" causality="parameter" variability="fixed" initial="exact" unit="s" min="1e-7" max="0.001" start="0.00025"/>
    <Boolean name="ripple" valueReference="34" description="Model the 9-piston flow ripple (false: ideal flow)" causality="parameter" variability="fixed" initial="exact" start="true"/>
    <Boolean name="sensor_noise" valueReference="35" description="Add Gaussian noise to the sensor outputs" causality="parameter" variability="fixed" initial="exact" start="true"/>
    <Int32 name="noise_seed" valueReference="36" description="Seed of the sensor noise" causality="parameter" variability="fixed" initial="exact" start="1"/>
    <Float64 name="pressure_noise" valueReference="37" description="Standard deviation of the pressure sensor noise" causality="parameter" variability="tunable" initial="exact" unit="bar" min="0.0" start="0.3"/>
    <Float64 name="position_noise" valueReference="38" description="Standard deviation of the position sensor noise" causality="parameter" variability="tunable" initial="exact" unit="m" min="0.0" start="5e-6"/>
    <Float64 name="noise_sample_time" valueReference="39" description="Sensor sample period: each noise sample is held this long" causality="parameter" variability="fixed" initial="exact" unit="s" min="1e-6" max="1.0" start="0.001"/>
    <Float64 name="piston_area" valueReference="40" description="Effective piston area A_p (bore 80 mm, rods 45 mm)" causality="parameter" variability="fixed" initial="exact" unit="m2" min="0.0" start="0.003436"/>
    <Float64 name="stroke" valueReference="41" description="Cylinder stroke L" causality="parameter" variability="fixed" initial="exact" unit="m" min="0.0" start="0.2"/>
    <Float64 name="dead_volume" valueReference="42" description="Dead volume V_d of the pressurized side" causality="parameter" variability="fixed" initial="exact" unit="m3" min="0.0" start="0.0001"/>
    <Float64 name="bulk_modulus" valueReference="43" description="Effective bulk modulus of the oil" causality="parameter" variability="fixed" initial="exact" unit="Pa" min="0.0" start="800000000.0"/>
    <Float64 name="charge_pressure" valueReference="44" description="Low-side charge pressure p_c" causality="parameter" variability="fixed" initial="exact" unit="bar" min="0.0" start="5.0"/>
    <Float64 name="relief_pressure" valueReference="45" description="Relief valve cracking pressure (on p_1)" causality="parameter" variability="fixed" initial="exact" unit="bar" min="0.0" start="250.0"/>
    <Float64 name="relief_gain" valueReference="46" description="Relief valve flow gain K_r" causality="parameter" variability="fixed" initial="exact" unit="m3/(s.Pa)" min="0.0" start="2e-10"/>
    <Float64 name="check_valve_gain" valueReference="47" description="Anti-cavitation check valve flow gain K_cv" causality="parameter" variability="fixed" initial="exact" unit="m3/(s.Pa)" min="0.0" start="2e-10"/>
    <Int32 name="piston_count" valueReference="48" description="Number of pump pistons N" causality="parameter" variability="fixed" initial="exact" min="1" max="99" start="9"/>
    <Float64 name="pump_displacement" valueReference="49" description="Pump displacement D_p per revolution" causality="parameter" variability="fixed" initial="exact" unit="cm3" min="0.0" start="6.3"/>
    <Float64 name="leakage_coefficient" valueReference="50" description="Total leakage coefficient C_t" causality="parameter" variability="fixed" initial="exact" unit="m3/(s.Pa)" min="0.0" start="5e-13"/>
    <Int32 name="pole_pairs" valueReference="51" description="Motor pole pairs p_n" causality="parameter" variability="fixed" initial="exact" min="1" max="64" start="4"/>
    <Float64 name="flux_linkage" valueReference="52" description="Permanent-magnet flux linkage psi_f" causality="parameter" variability="fixed" initial="exact" unit="Wb" min="0.0" start="0.25"/>
    <Float64 name="stator_resistance" valueReference="53" description="Stator resistance R_s" causality="parameter" variability="fixed" initial="exact" unit="Ohm" min="0.0" start="0.6"/>
    <Float64 name="q_inductance" valueReference="54" description="q-axis inductance L_q (= L_d)" causality="parameter" variability="fixed" initial="exact" unit="H" min="0.0" start="0.008"/>
    <Float64 name="inertia" valueReference="55" description="Inertia J of motor and pump" causality="parameter" variability="fixed" initial="exact" unit="kg.m2" min="0.0" start="0.004"/>
    <Float64 name="shaft_damping" valueReference="56" description="Shaft viscous damping D" causality="parameter" variability="fixed" initial="exact" unit="N.m.s/rad" min="0.0" start="0.002"/>
    <Float64 name="current_limit" valueReference="57" description="Drive current limit i_max (63 N.m peak)" causality="parameter" variability="fixed" initial="exact" unit="A" min="0.0" start="42.0"/>
    <Float64 name="voltage_limit" valueReference="58" description="Drive voltage limit U_max" causality="parameter" variability="fixed" initial="exact" unit="V" min="0.0" start="311.0"/>
    <Float64 name="speed_loop_bandwidth" valueReference="59" description="Speed loop natural frequency omega_n" causality="parameter" variability="fixed" initial="exact" unit="Hz" min="0.0" start="120.0"/>
    <Float64 name="speed_loop_damping" valueReference="60" description="Speed loop damping ratio zeta" causality="parameter" variability="fixed" initial="exact" min="0.0" start="0.7"/>
    <Float64 name="current_loop_bandwidth" valueReference="61" description="Current loop bandwidth omega_c" causality="parameter" variability="fixed" initial="exact" unit="Hz" min="0.0" start="1000.0"/>
    <Float64 name="moving_mass" valueReference="62" description="Moving mass m_t of piston and blank holder" causality="parameter" variability="fixed" initial="exact" unit="kg" min="0.0" start="300.0"/>
    <Float64 name="gravity" valueReference="63" description="Gravitational acceleration g" causality="parameter" variability="fixed" initial="exact" unit="m/s2" start="9.81"/>
    <Float64 name="contact_stiffness" valueReference="64" description="Slide-to-cushion contact stiffness K" causality="parameter" variability="fixed" initial="exact" unit="N/m" min="0.0" start="50000000.0"/>
    <Float64 name="contact_damping" valueReference="65" description="Slide-to-cushion contact damping c_c (Kelvin-Voigt, no tension); at most 1e7, far above critical (2.4e5), where the explicit solver would need a far smaller solver_step" causality="parameter" variability="fixed" initial="exact" unit="N.s/m" min="0.0" max="10000000.0" start="50000.0"/>
    <Float64 name="viscous_damping" valueReference="66" description="Viscous damping B_p of the piston" causality="parameter" variability="fixed" initial="exact" unit="N.s/m" min="0.0" start="3000.0"/>
    <Float64 name="end_stop_stiffness" valueReference="67" description="Stiffness K_es of the mechanical end stops" causality="parameter" variability="fixed" initial="exact" unit="N/m" min="0.0" start="1000000000.0"/>
    <Float64 name="end_stop_damping" valueReference="68" description="Damping c_es of the mechanical end stops" causality="parameter" variability="fixed" initial="exact" unit="N.s/m" min="0.0" start="100000.0"/>
    <Float64 name="coulomb_friction" valueReference="69" description="Coulomb friction F_k" causality="parameter" variability="fixed" initial="exact" unit="N" min="0.0" start="1200.0"/>
    <Float64 name="static_friction" valueReference="70" description="Maximum static friction F_j" causality="parameter" variability="fixed" initial="exact" unit="N" min="0.0" start="1500.0"/>
    <Float64 name="stribeck_velocity" valueReference="71" description="Stribeck velocity v_s" causality="parameter" variability="fixed" initial="exact" unit="m/s" min="0.0" start="0.008"/>
    <Float64 name="stribeck_exponent" valueReference="72" description="Stribeck exponent tau" causality="parameter" variability="fixed" initial="exact" min="0.0" start="2.0"/>
    <Float64 name="friction_smoothing_velocity" valueReference="73" description="Velocity v_eps of the tanh smoothing at v = 0" causality="parameter" variability="fixed" initial="exact" unit="m/s" min="0.0" start="0.001"/>
    <Float64 name="servo_strokes_per_minute" valueReference="74" description="Strokes per minute of the servo_stroke profile (period 60/n s, the first starting at t = 0)" causality="parameter" variability="fixed" initial="exact" unit="1/min" min="0.1" max="600.0" start="12.0"/>
    <Float64 name="servo_top_position" valueReference="75" description="Top of the servo_stroke profile in the cushion&apos;s frame (negative = above the cushion&apos;s top): the slide starts each stroke there at rest, and at t = 0 the plant starts there with the cushion at rest at initial_position (initial_gap is ignored); must lie above initial_position" causality="parameter" variability="fixed" initial="exact" unit="m" min="-2.0" max="2.0" start="-0.2"/>
    <Float64 name="servo_approach_speed" valueReference="76" description="Fast approach speed of the servo_stroke profile (a lower peak when the approach is too short to reach it)" causality="parameter" variability="fixed" initial="exact" unit="m/s" min="0.0" max="5.0" start="0.3"/>
    <Float64 name="servo_acceleration" valueReference="77" description="Acceleration of every ramp of the servo_stroke profile (the velocity is a continuous trapezoid)" causality="parameter" variability="fixed" initial="exact" unit="m/s2" min="0.0" max="100.0" start="2.0"/>
    <Float64 name="servo_draw_start" valueReference="78" description="Slide position (cushion frame) where the servo_stroke profile has slowed to servo_draw_speed; with the cushion waiting below it (initial_position or standby_position &gt;= 0 with the default -0.02 m) the slide meets it at the draw speed" causality="parameter" variability="fixed" initial="exact" unit="m" min="-2.0" max="2.0" start="-0.02"/>
    <Float64 name="servo_draw_speed" valueReference="79" description="Draw speed of the servo_stroke profile, from servo_draw_start until it slows to rest at servo_bdc_position" causality="parameter" variability="fixed" initial="exact" unit="m/s" min="0.0" max="5.0" start="0.03"/>
    <Float64 name="servo_bdc_position" valueReference="80" description="Bottom dead centre of the servo_stroke profile (cushion frame), where the slide comes to rest; below servo_draw_start, and within the cushion&apos;s stroke" causality="parameter" variability="fixed" initial="exact" unit="m" min="-2.0" max="2.0" start="0.06"/>
    <Float64 name="servo_dwell_time" valueReference="81" description="Dwell of the servo_stroke profile at bottom dead centre" causality="parameter" variability="fixed" initial="exact" unit="s" min="0.0" max="600.0" start="0.1"/>
    <Float64 name="servo_return_speed" valueReference="82" description="Return speed (upward) of the servo_stroke profile from bottom dead centre to its top" causality="parameter" variability="fixed" initial="exact" unit="m/s" min="0.0" max="5.0" start="0.3"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="3" dependencies=""/>
    <Output valueReference="4" dependencies=""/>
    <Output valueReference="5" dependencies=""/>
    <Output valueReference="6" dependencies=""/>
    <Output valueReference="7" dependencies=""/>
    <Output valueReference="8" dependencies=""/>
    <Output valueReference="9" dependencies=""/>
    <Output valueReference="10" dependencies=""/>
    <Output valueReference="11" dependencies=""/>
    <Output valueReference="12" dependencies=""/>
    <Output valueReference="13" dependencies=""/>
    <Output valueReference="14" dependencies=""/>
    <Output valueReference="15" dependencies=""/>
    <Output valueReference="16" dependencies=""/>
    <Output valueReference="17" dependencies=""/>
    <InitialUnknown valueReference="3" dependencies="18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="4" dependencies="18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="5" dependencies="18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="6" dependencies="18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="7" dependencies="1 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="8" dependencies="18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="9" dependencies="1 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="10" dependencies="1 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="11" dependencies="1 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="12" dependencies="1 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="13" dependencies="1 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="14" dependencies="0 1 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="15" dependencies="1 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="16" dependencies="18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="17" dependencies="18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 64 65 66 67 68 69 70 71 72 73 74 75 76 77 78 79 80 81 82" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
  </ModelStructure>
</fmiModelDescription>
