<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="AgriVehicle11Dof" guid="{573a8f27-bbc4-37c8-c73c-0e705f33d507}" description="11-DOF ride-vibration model of a six-wheel articulated electric-drive agricultural vehicle (road, engine and motor excitation), integrated exactly" version="0.1.0" generationTool="agrivib-fmu 0.1.0" license="MIT OR Apache-2.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="AgriVehicle11Dof" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="true" maxOutputDerivativeOrder="2" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="true"/>
  <UnitDefinitions>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="kg.m2">
      <BaseUnit kg="1" m="2"/>
    </Unit>
    <Unit name="N/m">
      <BaseUnit kg="1" s="-2"/>
    </Unit>
    <Unit name="N.s/m">
      <BaseUnit kg="1" s="-1"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
      <DisplayUnit name="km/h" factor="3.6"/>
    </Unit>
    <Unit name="1/m">
      <BaseUnit m="-1"/>
    </Unit>
    <Unit name="rpm">
      <BaseUnit s="-1" rad="1" factor="0.10471975511965977"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="rad">
      <BaseUnit rad="1"/>
      <DisplayUnit name="deg" factor="57.29577951308232"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="Hz">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
    </Unit>
    <Unit name="rad/s2">
      <BaseUnit s="-2" rad="1"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="RoadGrade" description="road grade of ISO 8608 / GB 7031">
      <Enumeration>
        <Item name="none" value="0" description="no random road"/>
        <Item name="A" value="1" description="grade A"/>
        <Item name="B" value="2" description="grade B"/>
        <Item name="C" value="3" description="grade C"/>
        <Item name="D" value="4" description="grade D"/>
        <Item name="E" value="5" description="grade E"/>
        <Item name="F" value="6" description="grade F"/>
        <Item name="G" value="7" description="grade G"/>
        <Item name="H" value="8" description="grade H"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="changes of state: initialisation, termination, reset, FMU states"/>
    <Category name="logCalls" description="every call of an fmi2 function with its arguments"/>
    <Category name="logStatusWarning" description="messages of calls that return fmi2Warning"/>
    <Category name="logStatusDiscard" description="messages of calls that return fmi2Discard"/>
    <Category name="logStatusError" description="messages of calls that return fmi2Error"/>
    <Category name="logStatusFatal" description="messages of calls that return fmi2Fatal"/>
    <Category name="logAll" description="all of the above"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.000390625"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="M0" valueReference="1000" description="sprung mass of both frames (no engine, no wheels, no beams)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="1" max="1000000" start="11000"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="I1" valueReference="1001" description="pitch inertia of the sprung mass about G" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.01" max="10000000" start="40000"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="I2" valueReference="1002" description="roll inertia of the front frame" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.01" max="10000000" start="3500"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="I3" valueReference="1003" description="roll inertia of the rear frame" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.01" max="10000000" start="6000"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="M1" valueReference="1004" description="mass of wheel 1 (front left) with its in-wheel motor" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="1" max="100000" start="550"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="M2" valueReference="1005" description="mass of wheel 2 (front right) with its in-wheel motor" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="1" max="100000" start="550"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="M3" valueReference="1006" description="mass of wheel 3 (middle left) with its in-wheel motor" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="1" max="100000" start="550"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="M4" valueReference="1007" description="mass of wheel 4 (middle right) with its in-wheel motor" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="1" max="100000" start="550"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="M5" valueReference="1008" description="mass of wheel 5 (rear left) with its in-wheel motor" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="1" max="100000" start="550"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="M6" valueReference="1009" description="mass of wheel 6 (rear right) with its in-wheel motor" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="1" max="100000" start="550"/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="I_beam" valueReference="1010" description="inertia of one balance beam about its pivot, wheels excluded" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.01" max="10000000" start="50"/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="Me" valueReference="1011" description="engine mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="1" max="100000" start="800"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="Ie1" valueReference="1012" description="engine pitch inertia (about its lateral axis)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.01" max="10000000" start="120"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="Ie2" valueReference="1013" description="engine roll inertia (about its longitudinal axis)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg.m2" min="0.01" max="10000000" start="50"/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="K1" valueReference="1014" description="front-left hydro-pneumatic spring, linearised" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/m" min="10" max="10000000000" start="400000"/>
    </ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="K2" valueReference="1015" description="front-right hydro-pneumatic spring, linearised" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/m" min="10" max="10000000000" start="400000"/>
    </ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="C1" valueReference="1016" description="front-left hydro-pneumatic damping" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/m" min="0" max="100000000" start="30000"/>
    </ScalarVariable>
    <!-- 18 -->
    <ScalarVariable name="C2" valueReference="1017" description="front-right hydro-pneumatic damping" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/m" min="0" max="100000000" start="30000"/>
    </ScalarVariable>
    <!-- 19 -->
    <ScalarVariable name="K7" valueReference="1018" description="tyre stiffness, wheel 1 (front left)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/m" min="10" max="10000000000" start="1000000"/>
    </ScalarVariable>
    <!-- 20 -->
    <ScalarVariable name="K8" valueReference="1019" description="tyre stiffness, wheel 2 (front right)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/m" min="10" max="10000000000" start="1000000"/>
    </ScalarVariable>
    <!-- 21 -->
    <ScalarVariable name="K9" valueReference="1020" description="tyre stiffness, wheel 3 (middle left)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/m" min="10" max="10000000000" start="1000000"/>
    </ScalarVariable>
    <!-- 22 -->
    <ScalarVariable name="K10" valueReference="1021" description="tyre stiffness, wheel 4 (middle right)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/m" min="10" max="10000000000" start="1000000"/>
    </ScalarVariable>
    <!-- 23 -->
    <ScalarVariable name="K11" valueReference="1022" description="tyre stiffness, wheel 5 (rear left)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/m" min="10" max="10000000000" start="1000000"/>
    </ScalarVariable>
    <!-- 24 -->
    <ScalarVariable name="K12" valueReference="1023" description="tyre stiffness, wheel 6 (rear right)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/m" min="10" max="10000000000" start="1000000"/>
    </ScalarVariable>
    <!-- 25 -->
    <ScalarVariable name="C7" valueReference="1024" description="tyre damping, wheel 1 (front left)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/m" min="0" max="100000000" start="8000"/>
    </ScalarVariable>
    <!-- 26 -->
    <ScalarVariable name="C8" valueReference="1025" description="tyre damping, wheel 2 (front right)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/m" min="0" max="100000000" start="8000"/>
    </ScalarVariable>
    <!-- 27 -->
    <ScalarVariable name="C9" valueReference="1026" description="tyre damping, wheel 3 (middle left)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/m" min="0" max="100000000" start="8000"/>
    </ScalarVariable>
    <!-- 28 -->
    <ScalarVariable name="C10" valueReference="1027" description="tyre damping, wheel 4 (middle right)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/m" min="0" max="100000000" start="8000"/>
    </ScalarVariable>
    <!-- 29 -->
    <ScalarVariable name="C11" valueReference="1028" description="tyre damping, wheel 5 (rear left)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/m" min="0" max="100000000" start="8000"/>
    </ScalarVariable>
    <!-- 30 -->
    <ScalarVariable name="C12" valueReference="1029" description="tyre damping, wheel 6 (rear right)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/m" min="0" max="100000000" start="8000"/>
    </ScalarVariable>
    <!-- 31 -->
    <ScalarVariable name="Ke" valueReference="1030" description="stiffness of each engine mount" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/m" min="10" max="10000000000" start="500000"/>
    </ScalarVariable>
    <!-- 32 -->
    <ScalarVariable name="Ce" valueReference="1031" description="damping of each engine mount" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/m" min="0" max="100000000" start="1200"/>
    </ScalarVariable>
    <!-- 33 -->
    <ScalarVariable name="L1" valueReference="1032" description="front axle ahead of G" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.01" max="100" start="2"/>
    </ScalarVariable>
    <!-- 34 -->
    <ScalarVariable name="L2" valueReference="1033" description="middle axle behind G" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.01" max="100" start="1.5"/>
    </ScalarVariable>
    <!-- 35 -->
    <ScalarVariable name="L3" valueReference="1034" description="middle to rear axle" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.01" max="100" start="1.5"/>
    </ScalarVariable>
    <!-- 36 -->
    <ScalarVariable name="L4" valueReference="1035" description="front track width" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.01" max="100" start="2"/>
    </ScalarVariable>
    <!-- 37 -->
    <ScalarVariable name="L5" valueReference="1036" description="rear track width" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.01" max="100" start="2"/>
    </ScalarVariable>
    <!-- 38 -->
    <ScalarVariable name="L6" valueReference="1037" description="cab ahead of G" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.01" max="100" start="1.2"/>
    </ScalarVariable>
    <!-- 39 -->
    <ScalarVariable name="L8" valueReference="1038" description="engine rear mounts ahead of the cab" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.01" max="100" start="0.4"/>
    </ScalarVariable>
    <!-- 40 -->
    <ScalarVariable name="L9" valueReference="1039" description="engine length (rear to front mounts)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.01" max="100" start="1"/>
    </ScalarVariable>
    <!-- 41 -->
    <ScalarVariable name="Lf" valueReference="1040" description="lateral spacing of the front engine mounts" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.01" max="100" start="0.7"/>
    </ScalarVariable>
    <!-- 42 -->
    <ScalarVariable name="Lr" valueReference="1041" description="lateral spacing of the rear engine mounts" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.01" max="100" start="0.8"/>
    </ScalarVariable>
    <!-- 43 -->
    <ScalarVariable name="speed" valueReference="1042" description="vehicle speed u (&gt; 0 while a road or block is on)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" displayUnit="km/h" min="0" max="60" start="8.333333333333334"/>
    </ScalarVariable>
    <!-- 44 -->
    <ScalarVariable name="road_grade" valueReference="1043" description="road grade of ISO 8608 / GB 7031: none = 0, A = 1 … H = 8" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="RoadGrade" start="0"/>
    </ScalarVariable>
    <!-- 45 -->
    <ScalarVariable name="road_seed" valueReference="1044" description="seed of the road&apos;s random phases" causality="parameter" variability="fixed" initial="exact">
      <Integer min="0" max="2147483647" start="1"/>
    </ScalarVariable>
    <!-- 46 -->
    <ScalarVariable name="road_n_min" valueReference="1045" description="lowest spatial frequency of the road" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/m" min="0.0001" max="16" start="0.011"/>
    </ScalarVariable>
    <!-- 47 -->
    <ScalarVariable name="road_n_max" valueReference="1046" description="highest spatial frequency of the road" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/m" min="0.0001" max="16" start="2.83"/>
    </ScalarVariable>
    <!-- 48 -->
    <ScalarVariable name="block_1_height" valueReference="1047" description="height of block 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="-1" max="1" start="0"/>
    </ScalarVariable>
    <!-- 49 -->
    <ScalarVariable name="block_2_height" valueReference="1048" description="height of block 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="-1" max="1" start="0"/>
    </ScalarVariable>
    <!-- 50 -->
    <ScalarVariable name="block_1_position" valueReference="1049" description="start of block 1, ahead of the front axle at the start time" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="-100000" max="100000" start="12.5"/>
    </ScalarVariable>
    <!-- 51 -->
    <ScalarVariable name="block_2_position" valueReference="1050" description="start of block 2, ahead of the front axle at the start time" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="-100000" max="100000" start="22.5"/>
    </ScalarVariable>
    <!-- 52 -->
    <ScalarVariable name="block_1_length" valueReference="1051" description="flat top of block 1" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0" max="1000" start="0.3"/>
    </ScalarVariable>
    <!-- 53 -->
    <ScalarVariable name="block_2_length" valueReference="1052" description="flat top of block 2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0" max="1000" start="0.3"/>
    </ScalarVariable>
    <!-- 54 -->
    <ScalarVariable name="block_edge" valueReference="1053" description="length of each raised-cosine block edge" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.001" max="100" start="0.05"/>
    </ScalarVariable>
    <!-- 55 -->
    <ScalarVariable name="engine_excitation" valueReference="1054" description="built-in engine force on (paper eq. 1)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- 56 -->
    <ScalarVariable name="motor_excitation" valueReference="1055" description="built-in motor forces on (paper eq. 4)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- 57 -->
    <ScalarVariable name="engine_speed" valueReference="1056" description="engine speed n" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rpm" min="0" max="20000" start="1500"/>
    </ScalarVariable>
    <!-- 58 -->
    <ScalarVariable name="engine_order" valueReference="1057" description="excitation order lambda of eq. 1" causality="parameter" variability="fixed" initial="exact">
      <Real min="0.01" max="100" start="1"/>
    </ScalarVariable>
    <!-- 59 -->
    <ScalarVariable name="engine_cylinders" valueReference="1058" description="cylinder count Z of eq. 1" causality="parameter" variability="fixed" initial="exact">
      <Integer min="1" max="64" start="6"/>
    </ScalarVariable>
    <!-- 60 -->
    <ScalarVariable name="engine_strokes" valueReference="1059" description="stroke count tau of eq. 1" causality="parameter" variability="fixed" initial="exact">
      <Integer min="1" max="8" start="4"/>
    </ScalarVariable>
    <!-- 61 -->
    <ScalarVariable name="engine_force" valueReference="1060" description="engine force amplitude" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N" min="0" max="10000000" start="25300"/>
    </ScalarVariable>
    <!-- 62 -->
    <ScalarVariable name="engine_phase" valueReference="1061" description="engine force phase" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" min="-100" max="100" start="0"/>
    </ScalarVariable>
    <!-- 63 -->
    <ScalarVariable name="motor_speed" valueReference="1062" description="drive motor speed" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rpm" min="0" max="50000" start="1200"/>
    </ScalarVariable>
    <!-- 64 -->
    <ScalarVariable name="motor_pole_pairs" valueReference="1063" description="drive motor pole pairs" causality="parameter" variability="fixed" initial="exact">
      <Integer min="1" max="100" start="3"/>
    </ScalarVariable>
    <!-- 65 -->
    <ScalarVariable name="motor_force" valueReference="1064" description="motor force amplitude, each wheel" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N" min="0" max="10000000" start="15600"/>
    </ScalarVariable>
    <!-- 66 -->
    <ScalarVariable name="motor_phase_1" valueReference="1065" description="phase of motor 1 (front left)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" min="-100" max="100" start="0"/>
    </ScalarVariable>
    <!-- 67 -->
    <ScalarVariable name="motor_phase_2" valueReference="1066" description="phase of motor 2 (front right)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" min="-100" max="100" start="0"/>
    </ScalarVariable>
    <!-- 68 -->
    <ScalarVariable name="motor_phase_3" valueReference="1067" description="phase of motor 3 (middle left)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" min="-100" max="100" start="0"/>
    </ScalarVariable>
    <!-- 69 -->
    <ScalarVariable name="motor_phase_4" valueReference="1068" description="phase of motor 4 (middle right)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" min="-100" max="100" start="0"/>
    </ScalarVariable>
    <!-- 70 -->
    <ScalarVariable name="motor_phase_5" valueReference="1069" description="phase of motor 5 (rear left)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" min="-100" max="100" start="0"/>
    </ScalarVariable>
    <!-- 71 -->
    <ScalarVariable name="motor_phase_6" valueReference="1070" description="phase of motor 6 (rear right)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad" displayUnit="deg" min="-100" max="100" start="0"/>
    </ScalarVariable>
    <!-- 72 -->
    <ScalarVariable name="L_hitch" valueReference="1071" description="hitch behind the rear axle (coupling port F_hitch)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0.01" max="100" start="0.8"/>
    </ScalarVariable>
    <!-- 73 -->
    <ScalarVariable name="gravity" valueReference="1072" description="gravitational acceleration g of the static tyre loads F_static_1..6 (K Y_s = -g M r)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" min="0" max="100" start="9.81"/>
    </ScalarVariable>
    <!-- 74 -->
    <ScalarVariable name="tyre_contact_length" valueReference="1073" description="tyre contact-patch length l: each tyre sees the built-in road and blocks averaged over [s - l/2, s + l/2] (0: point contact)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0" max="5" start="0"/>
    </ScalarVariable>
    <!-- 75 -->
    <ScalarVariable name="tyre_contact" valueReference="1074" description="tyre contact: 0 = linear (the paper&apos;s: a tyre may pull on the road), 1 = unilateral (a tyre carries load only while its deflection and its load are positive)" causality="parameter" variability="fixed" initial="exact">
      <Integer min="0" max="1" start="0"/>
    </ScalarVariable>
    <!-- 76 -->
    <ScalarVariable name="engine_frequency" valueReference="2000" description="engine excitation frequency of eq. 1, n lambda Z / (60 tau)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real unit="Hz"/>
    </ScalarVariable>
    <!-- 77 -->
    <ScalarVariable name="motor_frequency" valueReference="2001" description="motor excitation frequency of eq. 4, 2 n p / 60" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real unit="Hz"/>
    </ScalarVariable>
    <!-- 78 -->
    <ScalarVariable name="f_n_1" valueReference="2002" description="undamped natural frequency 1 (ascending)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real unit="Hz"/>
    </ScalarVariable>
    <!-- 79 -->
    <ScalarVariable name="f_n_2" valueReference="2003" description="undamped natural frequency 2 (ascending)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real unit="Hz"/>
    </ScalarVariable>
    <!-- 80 -->
    <ScalarVariable name="f_n_3" valueReference="2004" description="undamped natural frequency 3 (ascending)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real unit="Hz"/>
    </ScalarVariable>
    <!-- 81 -->
    <ScalarVariable name="f_n_4" valueReference="2005" description="undamped natural frequency 4 (ascending)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real unit="Hz"/>
    </ScalarVariable>
    <!-- 82 -->
    <ScalarVariable name="f_n_5" valueReference="2006" description="undamped natural frequency 5 (ascending)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real unit="Hz"/>
    </ScalarVariable>
    <!-- 83 -->
    <ScalarVariable name="f_n_6" valueReference="2007" description="undamped natural frequency 6 (ascending)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real unit="Hz"/>
    </ScalarVariable>
    <!-- 84 -->
    <ScalarVariable name="f_n_7" valueReference="2008" description="undamped natural frequency 7 (ascending)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real unit="Hz"/>
    </ScalarVariable>
    <!-- 85 -->
    <ScalarVariable name="f_n_8" valueReference="2009" description="undamped natural frequency 8 (ascending)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real unit="Hz"/>
    </ScalarVariable>
    <!-- 86 -->
    <ScalarVariable name="f_n_9" valueReference="2010" description="undamped natural frequency 9 (ascending)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real unit="Hz"/>
    </ScalarVariable>
    <!-- 87 -->
    <ScalarVariable name="f_n_10" valueReference="2011" description="undamped natural frequency 10 (ascending)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real unit="Hz"/>
    </ScalarVariable>
    <!-- 88 -->
    <ScalarVariable name="f_n_11" valueReference="2012" description="undamped natural frequency 11 (ascending)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real unit="Hz"/>
    </ScalarVariable>
    <!-- 89 -->
    <ScalarVariable name="F_static_1" valueReference="2013" description="static load of tyre 1 on a level road, positive in compression (K Y_s = -g M r; F_tyre_total_1 = F_static_1 + F_tyre_1)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 90 -->
    <ScalarVariable name="F_static_2" valueReference="2014" description="static load of tyre 2 on a level road, positive in compression (K Y_s = -g M r; F_tyre_total_2 = F_static_2 + F_tyre_2)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 91 -->
    <ScalarVariable name="F_static_3" valueReference="2015" description="static load of tyre 3 on a level road, positive in compression (K Y_s = -g M r; F_tyre_total_3 = F_static_3 + F_tyre_3)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 92 -->
    <ScalarVariable name="F_static_4" valueReference="2016" description="static load of tyre 4 on a level road, positive in compression (K Y_s = -g M r; F_tyre_total_4 = F_static_4 + F_tyre_4)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 93 -->
    <ScalarVariable name="F_static_5" valueReference="2017" description="static load of tyre 5 on a level road, positive in compression (K Y_s = -g M r; F_tyre_total_5 = F_static_5 + F_tyre_5)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 94 -->
    <ScalarVariable name="F_static_6" valueReference="2018" description="static load of tyre 6 on a level road, positive in compression (K Y_s = -g M r; F_tyre_total_6 = F_static_6 + F_tyre_6)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 95 -->
    <ScalarVariable name="z_road_1" valueReference="3000" description="road displacement under wheel 1 (added to the built-in sources)" causality="input" variability="continuous">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 96 -->
    <ScalarVariable name="z_road_2" valueReference="3001" description="road displacement under wheel 2 (added to the built-in sources)" causality="input" variability="continuous">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 97 -->
    <ScalarVariable name="z_road_3" valueReference="3002" description="road displacement under wheel 3 (added to the built-in sources)" causality="input" variability="continuous">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 98 -->
    <ScalarVariable name="z_road_4" valueReference="3003" description="road displacement under wheel 4 (added to the built-in sources)" causality="input" variability="continuous">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 99 -->
    <ScalarVariable name="z_road_5" valueReference="3004" description="road displacement under wheel 5 (added to the built-in sources)" causality="input" variability="continuous">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 100 -->
    <ScalarVariable name="z_road_6" valueReference="3005" description="road displacement under wheel 6 (added to the built-in sources)" causality="input" variability="continuous">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 101 -->
    <ScalarVariable name="v_road_1" valueReference="3006" description="road vertical velocity under wheel 1 (added to the built-in sources)" causality="input" variability="continuous">
      <Real unit="m/s" start="0"/>
    </ScalarVariable>
    <!-- 102 -->
    <ScalarVariable name="v_road_2" valueReference="3007" description="road vertical velocity under wheel 2 (added to the built-in sources)" causality="input" variability="continuous">
      <Real unit="m/s" start="0"/>
    </ScalarVariable>
    <!-- 103 -->
    <ScalarVariable name="v_road_3" valueReference="3008" description="road vertical velocity under wheel 3 (added to the built-in sources)" causality="input" variability="continuous">
      <Real unit="m/s" start="0"/>
    </ScalarVariable>
    <!-- 104 -->
    <ScalarVariable name="v_road_4" valueReference="3009" description="road vertical velocity under wheel 4 (added to the built-in sources)" causality="input" variability="continuous">
      <Real unit="m/s" start="0"/>
    </ScalarVariable>
    <!-- 105 -->
    <ScalarVariable name="v_road_5" valueReference="3010" description="road vertical velocity under wheel 5 (added to the built-in sources)" causality="input" variability="continuous">
      <Real unit="m/s" start="0"/>
    </ScalarVariable>
    <!-- 106 -->
    <ScalarVariable name="v_road_6" valueReference="3011" description="road vertical velocity under wheel 6 (added to the built-in sources)" causality="input" variability="continuous">
      <Real unit="m/s" start="0"/>
    </ScalarVariable>
    <!-- 107 -->
    <ScalarVariable name="F_motor_1" valueReference="3012" description="vertical motor force at wheel 1&apos;s centre, positive up (added to the built-in sources)" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <!-- 108 -->
    <ScalarVariable name="F_motor_2" valueReference="3013" description="vertical motor force at wheel 2&apos;s centre, positive up (added to the built-in sources)" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <!-- 109 -->
    <ScalarVariable name="F_motor_3" valueReference="3014" description="vertical motor force at wheel 3&apos;s centre, positive up (added to the built-in sources)" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <!-- 110 -->
    <ScalarVariable name="F_motor_4" valueReference="3015" description="vertical motor force at wheel 4&apos;s centre, positive up (added to the built-in sources)" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <!-- 111 -->
    <ScalarVariable name="F_motor_5" valueReference="3016" description="vertical motor force at wheel 5&apos;s centre, positive up (added to the built-in sources)" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <!-- 112 -->
    <ScalarVariable name="F_motor_6" valueReference="3017" description="vertical motor force at wheel 6&apos;s centre, positive up (added to the built-in sources)" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <!-- 113 -->
    <ScalarVariable name="F_engine" valueReference="3018" description="vertical engine force at its centre of gravity, positive up (added to the built-in sources)" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <!-- 114 -->
    <ScalarVariable name="F_cab" valueReference="3019" description="coupling port: vertical force on the front frame at the cab point (L6, 0), positive up (a seat or cab suspension pushing back) (added to the built-in sources)" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <!-- 115 -->
    <ScalarVariable name="F_hitch" valueReference="3020" description="coupling port: vertical force on the rear frame at the hitch (-(L2 + L3 + L_hitch), 0), positive up (an implement pushing back) (added to the built-in sources)" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <!-- 116 -->
    <ScalarVariable name="a_cab" valueReference="4000" description="vertical acceleration of the cab" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- 117 -->
    <ScalarVariable name="a_susp_fl" valueReference="4001" description="vertical acceleration of the front-left suspension top (upper fulcrum of the left suspension)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- 118 -->
    <ScalarVariable name="a_rear_frame" valueReference="4002" description="vertical acceleration of the rear frame at the left bogie pivot" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- 119 -->
    <ScalarVariable name="a_motor_fl" valueReference="4003" description="vertical acceleration of wheel 1 (upper fulcrum of the left motor)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- 120 -->
    <ScalarVariable name="F_tyre_1" valueReference="4004" description="dynamic load of tyre 1, positive in compression" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 121 -->
    <ScalarVariable name="F_tyre_2" valueReference="4005" description="dynamic load of tyre 2, positive in compression" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 122 -->
    <ScalarVariable name="F_tyre_3" valueReference="4006" description="dynamic load of tyre 3, positive in compression" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 123 -->
    <ScalarVariable name="F_tyre_4" valueReference="4007" description="dynamic load of tyre 4, positive in compression" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 124 -->
    <ScalarVariable name="F_tyre_5" valueReference="4008" description="dynamic load of tyre 5, positive in compression" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 125 -->
    <ScalarVariable name="F_tyre_6" valueReference="4009" description="dynamic load of tyre 6, positive in compression" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 126 -->
    <ScalarVariable name="d_susp_1" valueReference="4010" description="front suspension left deflection, top minus wheel, positive in extension" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 127 -->
    <ScalarVariable name="d_susp_2" valueReference="4011" description="front suspension right deflection, top minus wheel, positive in extension" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 128 -->
    <ScalarVariable name="z_a" valueReference="4012" description="bounce of the sprung mass at G" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 129 -->
    <ScalarVariable name="alpha" valueReference="4013" description="pitch of the sprung mass (&gt; 0 lifts the rear)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <!-- 130 -->
    <ScalarVariable name="theta_1" valueReference="4014" description="roll of the front frame (&gt; 0 lifts the left side)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <!-- 131 -->
    <ScalarVariable name="theta_2" valueReference="4015" description="roll of the rear frame" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <!-- 132 -->
    <ScalarVariable name="z_w1" valueReference="4016" description="vertical displacement of the front-left wheel" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 133 -->
    <ScalarVariable name="z_w2" valueReference="4017" description="vertical displacement of the front-right wheel" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 134 -->
    <ScalarVariable name="beta_1" valueReference="4018" description="angle of the left balance beam (&gt; 0 lifts its rear end)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <!-- 135 -->
    <ScalarVariable name="beta_2" valueReference="4019" description="angle of the right balance beam" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <!-- 136 -->
    <ScalarVariable name="z_e" valueReference="4020" description="bounce of the engine at its centre of gravity" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 137 -->
    <ScalarVariable name="alpha_e" valueReference="4021" description="engine pitch" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <!-- 138 -->
    <ScalarVariable name="theta_e" valueReference="4022" description="engine roll" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" displayUnit="deg"/>
    </ScalarVariable>
    <!-- 139 -->
    <ScalarVariable name="z_a_dot" valueReference="4023" description="velocity: bounce of the sprung mass at G" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 140 -->
    <ScalarVariable name="alpha_dot" valueReference="4024" description="velocity: pitch of the sprung mass (&gt; 0 lifts the rear)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- 141 -->
    <ScalarVariable name="theta_1_dot" valueReference="4025" description="velocity: roll of the front frame (&gt; 0 lifts the left side)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- 142 -->
    <ScalarVariable name="theta_2_dot" valueReference="4026" description="velocity: roll of the rear frame" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- 143 -->
    <ScalarVariable name="z_w1_dot" valueReference="4027" description="velocity: vertical displacement of the front-left wheel" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 144 -->
    <ScalarVariable name="z_w2_dot" valueReference="4028" description="velocity: vertical displacement of the front-right wheel" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 145 -->
    <ScalarVariable name="beta_1_dot" valueReference="4029" description="velocity: angle of the left balance beam (&gt; 0 lifts its rear end)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- 146 -->
    <ScalarVariable name="beta_2_dot" valueReference="4030" description="velocity: angle of the right balance beam" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- 147 -->
    <ScalarVariable name="z_e_dot" valueReference="4031" description="velocity: bounce of the engine at its centre of gravity" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 148 -->
    <ScalarVariable name="alpha_e_dot" valueReference="4032" description="velocity: engine pitch" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- 149 -->
    <ScalarVariable name="theta_e_dot" valueReference="4033" description="velocity: engine roll" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <!-- 150 -->
    <ScalarVariable name="z_a_ddot" valueReference="4034" description="acceleration: bounce of the sprung mass at G" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- 151 -->
    <ScalarVariable name="alpha_ddot" valueReference="4035" description="acceleration: pitch of the sprung mass (&gt; 0 lifts the rear)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <!-- 152 -->
    <ScalarVariable name="theta_1_ddot" valueReference="4036" description="acceleration: roll of the front frame (&gt; 0 lifts the left side)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <!-- 153 -->
    <ScalarVariable name="theta_2_ddot" valueReference="4037" description="acceleration: roll of the rear frame" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <!-- 154 -->
    <ScalarVariable name="z_w1_ddot" valueReference="4038" description="acceleration: vertical displacement of the front-left wheel" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- 155 -->
    <ScalarVariable name="z_w2_ddot" valueReference="4039" description="acceleration: vertical displacement of the front-right wheel" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- 156 -->
    <ScalarVariable name="beta_1_ddot" valueReference="4040" description="acceleration: angle of the left balance beam (&gt; 0 lifts its rear end)" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <!-- 157 -->
    <ScalarVariable name="beta_2_ddot" valueReference="4041" description="acceleration: angle of the right balance beam" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <!-- 158 -->
    <ScalarVariable name="z_e_ddot" valueReference="4042" description="acceleration: bounce of the engine at its centre of gravity" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- 159 -->
    <ScalarVariable name="alpha_e_ddot" valueReference="4043" description="acceleration: engine pitch" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <!-- 160 -->
    <ScalarVariable name="theta_e_ddot" valueReference="4044" description="acceleration: engine roll" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s2"/>
    </ScalarVariable>
    <!-- 161 -->
    <ScalarVariable name="z_cab" valueReference="4045" description="coupling port: vertical displacement of the cab point from static equilibrium" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 162 -->
    <ScalarVariable name="v_cab" valueReference="4046" description="coupling port: vertical velocity of the cab point" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 163 -->
    <ScalarVariable name="z_hitch" valueReference="4047" description="coupling port: vertical displacement of the hitch from static equilibrium" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 164 -->
    <ScalarVariable name="v_hitch" valueReference="4048" description="coupling port: vertical velocity of the hitch" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 165 -->
    <ScalarVariable name="a_hitch" valueReference="4049" description="coupling port: vertical acceleration of the hitch" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s2"/>
    </ScalarVariable>
    <!-- 166 -->
    <ScalarVariable name="F_tyre_total_1" valueReference="4050" description="total load of tyre 1, F_static_1 + F_tyre_1, positive in compression (below zero the linear model has the tyre pull on the road: lift-off)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 167 -->
    <ScalarVariable name="F_tyre_total_2" valueReference="4051" description="total load of tyre 2, F_static_2 + F_tyre_2, positive in compression (below zero the linear model has the tyre pull on the road: lift-off)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 168 -->
    <ScalarVariable name="F_tyre_total_3" valueReference="4052" description="total load of tyre 3, F_static_3 + F_tyre_3, positive in compression (below zero the linear model has the tyre pull on the road: lift-off)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 169 -->
    <ScalarVariable name="F_tyre_total_4" valueReference="4053" description="total load of tyre 4, F_static_4 + F_tyre_4, positive in compression (below zero the linear model has the tyre pull on the road: lift-off)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 170 -->
    <ScalarVariable name="F_tyre_total_5" valueReference="4054" description="total load of tyre 5, F_static_5 + F_tyre_5, positive in compression (below zero the linear model has the tyre pull on the road: lift-off)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 171 -->
    <ScalarVariable name="F_tyre_total_6" valueReference="4055" description="total load of tyre 6, F_static_6 + F_tyre_6, positive in compression (below zero the linear model has the tyre pull on the road: lift-off)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="116" dependencies="97 98 99 100 103 104 105 106 109 110 111 112 114 115" dependenciesKind="fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed"/>
      <Unknown index="117" dependencies="97 98 99 100 103 104 105 106 109 110 111 112 114 115" dependenciesKind="fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed"/>
      <Unknown index="118" dependencies="97 98 99 100 103 104 105 106 109 110 111 112 114 115" dependenciesKind="fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed"/>
      <Unknown index="119" dependencies="95 101 107" dependenciesKind="fixed fixed fixed"/>
      <Unknown index="120" dependencies="95 101" dependenciesKind="fixed fixed"/>
      <Unknown index="121" dependencies="96 102" dependenciesKind="fixed fixed"/>
      <Unknown index="122" dependencies="97 103" dependenciesKind="fixed fixed"/>
      <Unknown index="123" dependencies="98 104" dependenciesKind="fixed fixed"/>
      <Unknown index="124" dependencies="99 105" dependenciesKind="fixed fixed"/>
      <Unknown index="125" dependencies="100 106" dependenciesKind="fixed fixed"/>
      <Unknown index="126" dependencies=""/>
      <Unknown index="127" dependencies=""/>
      <Unknown index="128" dependencies=""/>
      <Unknown index="129" dependencies=""/>
      <Unknown index="130" dependencies=""/>
      <Unknown index="131" dependencies=""/>
      <Unknown index="132" dependencies=""/>
      <Unknown index="133" dependencies=""/>
      <Unknown index="134" dependencies=""/>
      <Unknown index="135" dependencies=""/>
      <Unknown index="136" dependencies=""/>
      <Unknown index="137" dependencies=""/>
      <Unknown index="138" dependencies=""/>
      <Unknown index="139" dependencies=""/>
      <Unknown index="140" dependencies=""/>
      <Unknown index="141" dependencies=""/>
      <Unknown index="142" dependencies=""/>
      <Unknown index="143" dependencies=""/>
      <Unknown index="144" dependencies=""/>
      <Unknown index="145" dependencies=""/>
      <Unknown index="146" dependencies=""/>
      <Unknown index="147" dependencies=""/>
      <Unknown index="148" dependencies=""/>
      <Unknown index="149" dependencies=""/>
      <Unknown index="150" dependencies="97 98 99 100 103 104 105 106 109 110 111 112 114 115" dependenciesKind="fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed"/>
      <Unknown index="151" dependencies="97 98 99 100 103 104 105 106 109 110 111 112 114 115" dependenciesKind="fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed"/>
      <Unknown index="152" dependencies=""/>
      <Unknown index="153" dependencies="97 98 99 100 103 104 105 106 109 110 111 112 114 115" dependenciesKind="fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed"/>
      <Unknown index="154" dependencies="95 101 107" dependenciesKind="fixed fixed fixed"/>
      <Unknown index="155" dependencies="96 102 108" dependenciesKind="fixed fixed fixed"/>
      <Unknown index="156" dependencies="97 98 99 100 103 104 105 106 109 110 111 112 114 115" dependenciesKind="fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed"/>
      <Unknown index="157" dependencies="97 98 99 100 103 104 105 106 109 110 111 112 114 115" dependenciesKind="fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed"/>
      <Unknown index="158" dependencies="113" dependenciesKind="fixed"/>
      <Unknown index="159" dependencies=""/>
      <Unknown index="160" dependencies=""/>
      <Unknown index="161" dependencies=""/>
      <Unknown index="162" dependencies=""/>
      <Unknown index="163" dependencies=""/>
      <Unknown index="164" dependencies=""/>
      <Unknown index="165" dependencies="97 98 99 100 103 104 105 106 109 110 111 112 114 115" dependenciesKind="fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed fixed"/>
      <Unknown index="166" dependencies="95 101" dependenciesKind="fixed fixed"/>
      <Unknown index="167" dependencies="96 102" dependenciesKind="fixed fixed"/>
      <Unknown index="168" dependencies="97 103" dependenciesKind="fixed fixed"/>
      <Unknown index="169" dependencies="98 104" dependenciesKind="fixed fixed"/>
      <Unknown index="170" dependencies="99 105" dependenciesKind="fixed fixed"/>
      <Unknown index="171" dependencies="100 106" dependenciesKind="fixed fixed"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="76"/>
      <Unknown index="77"/>
      <Unknown index="78"/>
      <Unknown index="79"/>
      <Unknown index="80"/>
      <Unknown index="81"/>
      <Unknown index="82"/>
      <Unknown index="83"/>
      <Unknown index="84"/>
      <Unknown index="85"/>
      <Unknown index="86"/>
      <Unknown index="87"/>
      <Unknown index="88"/>
      <Unknown index="89"/>
      <Unknown index="90"/>
      <Unknown index="91"/>
      <Unknown index="92"/>
      <Unknown index="93"/>
      <Unknown index="94"/>
      <Unknown index="116"/>
      <Unknown index="117"/>
      <Unknown index="118"/>
      <Unknown index="119"/>
      <Unknown index="120"/>
      <Unknown index="121"/>
      <Unknown index="122"/>
      <Unknown index="123"/>
      <Unknown index="124"/>
      <Unknown index="125"/>
      <Unknown index="126"/>
      <Unknown index="127"/>
      <Unknown index="128"/>
      <Unknown index="129"/>
      <Unknown index="130"/>
      <Unknown index="131"/>
      <Unknown index="132"/>
      <Unknown index="133"/>
      <Unknown index="134"/>
      <Unknown index="135"/>
      <Unknown index="136"/>
      <Unknown index="137"/>
      <Unknown index="138"/>
      <Unknown index="139"/>
      <Unknown index="140"/>
      <Unknown index="141"/>
      <Unknown index="142"/>
      <Unknown index="143"/>
      <Unknown index="144"/>
      <Unknown index="145"/>
      <Unknown index="146"/>
      <Unknown index="147"/>
      <Unknown index="148"/>
      <Unknown index="149"/>
      <Unknown index="150"/>
      <Unknown index="151"/>
      <Unknown index="152"/>
      <Unknown index="153"/>
      <Unknown index="154"/>
      <Unknown index="155"/>
      <Unknown index="156"/>
      <Unknown index="157"/>
      <Unknown index="158"/>
      <Unknown index="159"/>
      <Unknown index="160"/>
      <Unknown index="161"/>
      <Unknown index="162"/>
      <Unknown index="163"/>
      <Unknown index="164"/>
      <Unknown index="165"/>
      <Unknown index="166"/>
      <Unknown index="167"/>
      <Unknown index="168"/>
      <Unknown index="169"/>
      <Unknown index="170"/>
      <Unknown index="171"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
