<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="DieCushionController" instantiationToken="{faac6f98-09ee-e5c6-fcf2-6b5033789103}" description="Die cushion pressure controller: ESO + constrained MPC (active-set QP solver, Clarabel fallback), plain MPC and PID baselines" author="die-cushion-fmu developers" version="0.1.0" generationTool="die-cushion fmi3 export layer 0.1.0" generationDateAndTime="2026-12-14T00:00:00Z" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="DieCushionController" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false" providesEvaluateDiscreteStates="false"/>
  <UnitDefinitions>
    <Unit name="bar">
      <BaseUnit kg="1" m="-1" s="-2" factor="100000.0"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="rpm">
      <BaseUnit s="-1" rad="1" factor="0.10471975511965977"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="bar/s">
      <BaseUnit kg="1" m="-1" s="-3" factor="100000.0"/>
    </Unit>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
    </Unit>
    <Unit name="rpm/bar">
      <BaseUnit kg="-1" m="1" s="1" rad="1" factor="1.0471975511965976e-6"/>
    </Unit>
    <Unit name="rpm/(bar.s)">
      <BaseUnit kg="-1" m="1" rad="1" factor="1.0471975511965976e-6"/>
    </Unit>
    <Unit name="rpm.s/bar">
      <BaseUnit kg="-1" m="1" s="2" rad="1" factor="1.0471975511965976e-6"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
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
    <Unit name="cm3">
      <BaseUnit m="3" factor="1e-6"/>
    </Unit>
    <Unit name="m3/(s.Pa)">
      <BaseUnit kg="-1" m="4" s="1"/>
    </Unit>
    <Unit name="N/m">
      <BaseUnit kg="1" s="-2"/>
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
    <Float64 name="time" valueReference="89" description="Simulation time" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="pressure_ref" valueReference="0" description="Pressure reference (used when ref_profile = external)" causality="input" variability="continuous" unit="bar" start="10.0"/>
    <Float64 name="pressure" valueReference="1" description="Measured cushion pressure" causality="input" variability="continuous" unit="bar" start="10.0"/>
    <Float64 name="position" valueReference="2" description="Measured piston position" causality="input" variability="continuous" unit="m" start="0.0"/>
    <Float64 name="pump_speed" valueReference="3" description="Measured pump speed from the servo drive (optional: negative = not connected; then the controller starts from initial_command)" causality="input" variability="continuous" unit="rpm" start="-1.0"/>
    <Float64 name="slide_position" valueReference="4" description="Press slide position in the cushion&apos;s frame (downward positive, 0 at the cushion&apos;s top), read when use_slide_position = true" causality="input" variability="continuous" unit="m" start="0.0"/>
    <Float64 name="pump_speed_cmd" valueReference="5" description="Pump speed command to the servo drive" causality="output" variability="discrete" initial="calculated" unit="rpm"/>
    <Float64 name="velocity_estimate" valueReference="6" description="Piston velocity estimate used by the strategy" causality="output" variability="discrete" initial="calculated" unit="m/s"/>
    <Float64 name="disturbance_estimate" valueReference="7" description="Total disturbance on the pressure equation (ESO; 0 otherwise)" causality="output" variability="discrete" initial="calculated" unit="bar/s"/>
    <Float64 name="pressure_estimate" valueReference="8" description="Pressure the strategy works from (ESO estimate or measurement)" causality="output" variability="discrete" initial="calculated" unit="bar"/>
    <Float64 name="pressure_reference" valueReference="9" description="Pressure reference of the last sample" causality="output" variability="discrete" initial="calculated" unit="bar"/>
    <Int32 name="solver_status" valueReference="10" description="0 solved, 1 almost solved, 2 fallback after a solver failure, 3 no solver (pid)" causality="output" variability="discrete" initial="calculated"/>
    <Int32 name="solver_iterations" valueReference="11" description="Iterations of the QP solver that gave the last command (active-set steps or interior-point iterations)" causality="output" variability="discrete" initial="calculated"/>
    <Int32 name="qp_solver_used" valueReference="12" description="QP solver that gave the last command: 0 none (pid or fallback), 1 active set, 2 Clarabel" causality="output" variability="discrete" initial="calculated"/>
    <Int32 name="cycle_phase" valueReference="13" description="Stroke phase: 0 stroke mode off, 1 standby, 2 pre-acceleration, 3 draw, 4 lock, 5 return" causality="output" variability="discrete" initial="calculated"/>
    <Float64 name="position_reference" valueReference="14" description="Position reference of the stroke&apos;s position loop (the measured position in the draw and with stroke_mode = 0)" causality="output" variability="discrete" initial="calculated" unit="m"/>
    <Int32 name="strategy" valueReference="15" description="Control strategy (1 = pid, 2 = mpc, 3 = eso_mpc, 4 = ga_eso_mpc)" causality="parameter" variability="fixed" initial="exact" min="1" max="4" start="4"/>
    <Float64 name="sample_time" valueReference="16" description="Controller sample time T_s" causality="parameter" variability="fixed" initial="exact" unit="s" min="1e-5" max="0.1" start="0.001"/>
    <Float64 name="initial_command" valueReference="17" description="Pump speed command before the first sample when pump_speed is not connected" causality="parameter" variability="fixed" initial="exact" unit="rpm" start="0.0"/>
    <Int32 name="ref_profile" valueReference="18" description="Source of the pressure reference (1 = external, 2 = step, 3 = levels)" causality="parameter" variability="fixed" initial="exact" min="1" max="3" start="2"/>
    <Float64 name="ref_initial" valueReference="19" description="Reference before the step" causality="parameter" variability="fixed" initial="exact" unit="bar" min="0.0" max="400.0" start="10.0"/>
    <Float64 name="ref_step_time" valueReference="20" description="Time of the reference step" causality="parameter" variability="fixed" initial="exact" unit="s" start="1.0"/>
    <Float64 name="ref_step_value" valueReference="21" description="Reference after the step" causality="parameter" variability="fixed" initial="exact" unit="bar" min="0.0" max="400.0" start="100.0"/>
    <Float64 name="ref_ramp_duration" valueReference="22" description="Duration of each reference change (0: a step)" causality="parameter" variability="fixed" initial="exact" unit="s" min="0.0" max="100.0" start="0.0"/>
    <Float64 name="ref_level2_time" valueReference="23" description="Time of the second level (ref_profile = levels)" causality="parameter" variability="fixed" initial="exact" unit="s" start="1.6"/>
    <Float64 name="ref_level2_value" valueReference="24" description="Second level (ref_profile = levels)" causality="parameter" variability="fixed" initial="exact" unit="bar" min="0.0" max="400.0" start="150.0"/>
    <Float64 name="ref_level3_time" valueReference="25" description="Time of the third level (ref_profile = levels)" causality="parameter" variability="fixed" initial="exact" unit="s" start="2.2"/>
    <Float64 name="ref_level3_value" valueReference="26" description="Third level (ref_profile = levels)" causality="parameter" variability="fixed" initial="exact" unit="bar" min="0.0" max="400.0" start="80.0"/>
    <Int32 name="prediction_horizon" valueReference="27" description="Prediction horizon H_p, samples" causality="parameter" variability="fixed" initial="exact" min="1" max="200" start="30"/>
    <Int32 name="control_horizon" valueReference="28" description="Control horizon H_c, samples (&lt;= H_p)" causality="parameter" variability="fixed" initial="exact" min="1" max="50" start="5"/>
    <Float64 name="weight_q" valueReference="29" description="Pressure tracking weight Q, per bar^2 (mpc, eso_mpc)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="100.0"/>
    <Float64 name="weight_r" valueReference="30" description="Speed increment weight R, per rpm^2" causality="parameter" variability="fixed" initial="exact" min="0.0" start="1.0"/>
    <Float64 name="weight_s" valueReference="31" description="Speed weight S, per rpm^2 (mpc, eso_mpc)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="0.01"/>
    <Float64 name="weight_rho" valueReference="32" description="Quadratic weight rho of the pressure bounds&apos; slacks, per bar^2" causality="parameter" variability="fixed" initial="exact" min="0.0" start="1000.0"/>
    <Float64 name="weight_band_l1" valueReference="33" description="L1 weight of the soft band&apos;s slack, per bar" causality="parameter" variability="fixed" initial="exact" min="0.0" start="100.0"/>
    <Float64 name="weight_hard" valueReference="34" description="L1 (exact) weight of the hard pressure bounds&apos; slack, per bar" causality="parameter" variability="fixed" initial="exact" min="0.0" start="10000000.0"/>
    <Float64 name="tuned_weight_q" valueReference="35" description="Q of ga_eso_mpc, per bar^2 (GA-tuned: tuning/ga_eso_mpc.json)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="362.81548691918215"/>
    <Float64 name="tuned_weight_s" valueReference="36" description="S of ga_eso_mpc, per rpm^2 (GA-tuned: tuning/ga_eso_mpc.json)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="0.0"/>
    <Float64 name="tuned_weight_r" valueReference="37" description="R of ga_eso_mpc, per rpm^2 (GA-tuned: tuning/ga_eso_mpc.json)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="0.4912331476820171"/>
    <Float64 name="tuned_weight_rho" valueReference="38" description="rho of ga_eso_mpc, per bar^2 (GA-tuned: tuning/ga_eso_mpc.json)" causality="parameter" variability="fixed" initial="exact" min="0.0" start="8301.625225608062"/>
    <Float64 name="tuned_eso_position_bandwidth" valueReference="39" description="omega_x of ga_eso_mpc (GA-tuned: tuning/ga_eso_mpc.json)" causality="parameter" variability="fixed" initial="exact" unit="rad/s" min="0.0" start="148.988777790891"/>
    <Float64 name="tuned_eso_pressure_bandwidth" valueReference="40" description="omega_p of ga_eso_mpc (GA-tuned: tuning/ga_eso_mpc.json)" causality="parameter" variability="fixed" initial="exact" unit="rad/s" min="0.0" start="100.03578174508785"/>
    <Int32 name="input_penalty" valueReference="41" description="What the S term penalizes (1 = deviation, 2 = absolute)" causality="parameter" variability="fixed" initial="exact" min="1" max="2" start="1"/>
    <Int32 name="qp_solver" valueReference="42" description="Solver of the MPC&apos;s QP (1 = active_set, 2 = clarabel)" causality="parameter" variability="fixed" initial="exact" min="1" max="2" start="1"/>
    <Int32 name="max_iterations" valueReference="43" description="Iteration limit of Clarabel&apos;s interior-point method" causality="parameter" variability="fixed" initial="exact" min="1" max="1000" start="50"/>
    <Float64 name="speed_min" valueReference="44" description="Lowest pump speed command" causality="parameter" variability="fixed" initial="exact" unit="rpm" start="0.0"/>
    <Float64 name="speed_max" valueReference="45" description="Highest pump speed command (above speed_min)" causality="parameter" variability="fixed" initial="exact" unit="rpm" start="1500.0"/>
    <Float64 name="rate_limit" valueReference="46" description="Largest change of the command per sample" causality="parameter" variability="fixed" initial="exact" unit="rpm" min="0.0" start="100.0"/>
    <Float64 name="band_lower" valueReference="47" description="Lower edge of the soft band, fraction of the reference" causality="parameter" variability="fixed" initial="exact" min="0.0" start="0.975"/>
    <Float64 name="band_upper" valueReference="48" description="Upper edge of the soft band, fraction of the reference" causality="parameter" variability="fixed" initial="exact" min="0.0" start="1.025"/>
    <Float64 name="hard_upper" valueReference="49" description="Hard upper pressure bound, fraction of the reference" causality="parameter" variability="fixed" initial="exact" min="0.0" start="1.075"/>
    <Float64 name="hard_lower" valueReference="50" description="Hard lower pressure bound once in the band, fraction of the reference" causality="parameter" variability="fixed" initial="exact" min="0.0" start="0.95"/>
    <Float64 name="eso_position_bandwidth" valueReference="51" description="Position observer bandwidth omega_x (poles at -omega_x)" causality="parameter" variability="fixed" initial="exact" unit="rad/s" min="0.0" start="30.0"/>
    <Float64 name="eso_pressure_bandwidth" valueReference="52" description="Pressure ESO bandwidth omega_p (poles at -omega_p)" causality="parameter" variability="fixed" initial="exact" unit="rad/s" min="0.0" start="50.0"/>
    <Float64 name="velocity_filter" valueReference="53" description="Low-pass time constant of the finite-difference velocity (mpc, pid)" causality="parameter" variability="fixed" initial="exact" unit="s" min="0.0" start="0.01"/>
    <Float64 name="pid_kp" valueReference="54" description="PID proportional gain (GA-tuned: tuning/pid.json)" causality="parameter" variability="fixed" initial="exact" unit="rpm/bar" min="0.0" start="63.77507449525153"/>
    <Float64 name="pid_ki" valueReference="55" description="PID integral gain (GA-tuned: tuning/pid.json)" causality="parameter" variability="fixed" initial="exact" unit="rpm/(bar.s)" min="0.0" start="3370.1636497977815"/>
    <Float64 name="pid_kd" valueReference="56" description="PID derivative gain (GA-tuned: tuning/pid.json)" causality="parameter" variability="fixed" initial="exact" unit="rpm.s/bar" min="0.0" start="0.0007587931082980381"/>
    <Float64 name="pid_derivative_filter" valueReference="57" description="PID derivative filter time constant" causality="parameter" variability="fixed" initial="exact" unit="s" min="0.0" start="0.005"/>
    <Int32 name="stroke_mode" valueReference="58" description="1: run whole press strokes (standby, pre-acceleration, draw, lock, return); 0: pressure control alone (SPEC §3)" causality="parameter" variability="fixed" initial="exact" min="0" max="1" start="0"/>
    <Float64 name="standby_position" valueReference="59" description="Position held in standby, waiting for the slide (&lt;= model_stroke)" causality="parameter" variability="fixed" initial="exact" unit="m" min="0.0" start="0.01"/>
    <Float64 name="preacceleration_ratio" valueReference="60" description="Cushion speed at contact over the slide&apos;s (pre-acceleration, with use_slide_position)" causality="parameter" variability="fixed" initial="exact" min="0.0" max="1.0" start="0.7"/>
    <Float64 name="preacceleration_limit" valueReference="61" description="Largest acceleration of the pre-acceleration" causality="parameter" variability="fixed" initial="exact" unit="m/s2" min="0.0" start="1.5"/>
    <UInt64 name="profile_points" valueReference="62" description="Number of pressure profile points used in the draw (0: the pressure reference of ref_profile)" causality="structuralParameter" variability="fixed" initial="exact" min="0" max="8" start="1"/>
    <Float64 name="profile_stroke" valueReference="63" description="Stroke of each profile point (m)" causality="parameter" variability="fixed" initial="exact" unit="m" min="0.0" start="0.0">
      <Dimension valueReference="62"/>
    </Float64>
    <Float64 name="profile_pressure" valueReference="71" description="Pressure of each profile point (bar)" causality="parameter" variability="fixed" initial="exact" unit="bar" min="0.0" max="400.0" start="100.0">
      <Dimension valueReference="62"/>
    </Float64>
    <Float64 name="lock_time" valueReference="79" description="Time the cushion holds its bottom-dead-centre position" causality="parameter" variability="fixed" initial="exact" unit="s" min="0.0" start="1.5"/>
    <Float64 name="return_speed" valueReference="80" description="Highest speed of the return to standby_position" causality="parameter" variability="fixed" initial="exact" unit="m/s" min="0.0" start="0.03"/>
    <Boolean name="use_slide_position" valueReference="81" description="Read the slide_position input (contact, bottom dead centre, pre-acceleration, return margin); false: from the pressure and the cushion&apos;s motion" causality="parameter" variability="fixed" initial="exact" start="false"/>
    <Float64 name="model_piston_area" valueReference="82" description="Prediction model: piston area A_p" causality="parameter" variability="fixed" initial="exact" unit="m2" min="0.0" start="0.003436"/>
    <Float64 name="model_stroke" valueReference="83" description="Prediction model: stroke L" causality="parameter" variability="fixed" initial="exact" unit="m" min="0.0" start="0.2"/>
    <Float64 name="model_dead_volume" valueReference="84" description="Prediction model: dead volume V_d" causality="parameter" variability="fixed" initial="exact" unit="m3" min="0.0" start="0.0001"/>
    <Float64 name="model_bulk_modulus" valueReference="85" description="Prediction model: bulk modulus beta_e" causality="parameter" variability="fixed" initial="exact" unit="Pa" min="0.0" start="800000000.0"/>
    <Float64 name="model_pump_displacement" valueReference="86" description="Prediction model: pump displacement D_p per revolution" causality="parameter" variability="fixed" initial="exact" unit="cm3" min="0.0" start="6.3"/>
    <Float64 name="model_leakage_coefficient" valueReference="87" description="Prediction model: leakage coefficient C_t" causality="parameter" variability="fixed" initial="exact" unit="m3/(s.Pa)" min="0.0" start="5e-13"/>
    <Float64 name="model_contact_stiffness" valueReference="88" description="Prediction model: slide-cushion contact stiffness K, in series with the oil (0: rigid)" causality="parameter" variability="fixed" initial="exact" unit="N/m" min="0.0" start="50000000.0"/>
  </ModelVariables>
  <ModelStructure>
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
    <InitialUnknown valueReference="5" dependencies="3 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 71 79 80 81 82 83 84 85 86 87 88" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="6" dependencies="1 3 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 71 79 80 81 82 83 84 85 86 87 88" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="7" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 71 79 80 81 82 83 84 85 86 87 88" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="8" dependencies="1 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 71 79 80 81 82 83 84 85 86 87 88" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="9" dependencies="0 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 71 79 80 81 82 83 84 85 86 87 88" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="10" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 71 79 80 81 82 83 84 85 86 87 88" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="11" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 71 79 80 81 82 83 84 85 86 87 88" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="12" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 71 79 80 81 82 83 84 85 86 87 88" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="13" dependencies="15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 71 79 80 81 82 83 84 85 86 87 88" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="14" dependencies="2 15 16 17 18 19 20 21 22 23 24 25 26 27 28 29 30 31 32 33 34 35 36 37 38 39 40 41 42 43 44 45 46 47 48 49 50 51 52 53 54 55 56 57 58 59 60 61 62 63 71 79 80 81 82 83 84 85 86 87 88" dependenciesKind="dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent dependent"/>
  </ModelStructure>
</fmiModelDescription>
