<?xml version="1.0" encoding="UTF-8"?>
<!-- RigidRotor: a gear-side stand-in written in C (rigid_rotor.c; value references as there). A static
     file, as a user writes one; scenarios/user_fmus/build_rigid_rotor.py compiles the binary and zips both. -->
<fmiModelDescription fmiVersion="2.0" modelName="RigidRotor" guid="{4f6c2a1e-8d3b-4e5f-9a70-5b1c2d3e4f60}"
  description="Pinion and gear as rigid bodies on their journals (lateral DOFs, support stiffness and damping, unbalance, gravity; no mesh), RK4 sub-steps; a gear-side stand-in with Gear8Dof's coupling variables; C, no Python"
  author="gearcosim" version="1.0" generationTool="hand-written (gearcosim example)" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="RigidRotor" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="false"
    canGetAndSetFMUstate="true" canSerializeFMUstate="false" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="1"><BaseUnit/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="N/m"><BaseUnit kg="1" s="-2"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="rpm"><BaseUnit rad="1" s="-1" factor="0.10471975511965977"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusWarning" description="warnings"/>
    <Category name="logStatusDiscard" description="refused steps (fmi2Discard)"/>
    <Category name="logStatusError" description="errors: calls out of order, parameters out of range (fmi2Error)"/>
    <Category name="logStatusFatal" description="fatal errors"/>
    <Category name="logAll" description="every message"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="0.05" stepSize="4e-05"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="Fpx" valueReference="0" description="damper force on the pinion journal, x_p [N]" causality="input" variability="continuous">
      <Real start="0.0" unit="N"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="Fpy" valueReference="1" description="damper force on the pinion journal, y_p [N]" causality="input" variability="continuous">
      <Real start="0.0" unit="N"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="Fgx" valueReference="2" description="damper force on the gear journal, x_g [N]" causality="input" variability="continuous">
      <Real start="0.0" unit="N"/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="Fgy" valueReference="3" description="damper force on the gear journal, y_g [N]" causality="input" variability="continuous">
      <Real start="0.0" unit="N"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="x_p" valueReference="4" description="pinion displacement along x_p [m]" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="y_p" valueReference="5" description="pinion displacement along y_p [m]" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="vx_p" valueReference="6" description="pinion velocity along x_p [m/s]" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="vy_p" valueReference="7" description="pinion velocity along y_p [m/s]" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="x_g" valueReference="8" description="gear displacement along x_g [m]" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="y_g" valueReference="9" description="gear displacement along y_g [m]" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="vx_g" valueReference="10" description="gear velocity along x_g [m/s]" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="vy_g" valueReference="11" description="gear velocity along y_g [m/s]" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="m_p" valueReference="12" description="pinion mass [kg]" causality="parameter" variability="fixed">
      <Real start="0.8" min="0.001" max="1000" unit="kg"/>
    </ScalarVariable>
    <!-- index 14 -->
    <ScalarVariable name="m_g" valueReference="13" description="gear mass [kg]" causality="parameter" variability="fixed">
      <Real start="1.5" min="0.001" max="1000" unit="kg"/>
    </ScalarVariable>
    <!-- index 15 -->
    <ScalarVariable name="e_p" valueReference="14" description="pinion mass eccentricity (unbalance) [m]" causality="parameter" variability="fixed">
      <Real start="2e-05" min="0" max="0.1" unit="m"/>
    </ScalarVariable>
    <!-- index 16 -->
    <ScalarVariable name="e_g" valueReference="15" description="gear mass eccentricity (unbalance) [m]" causality="parameter" variability="fixed">
      <Real start="2e-05" min="0" max="0.1" unit="m"/>
    </ScalarVariable>
    <!-- index 17 -->
    <ScalarVariable name="k_px" valueReference="16" description="pinion support stiffness x [N/m]" causality="parameter" variability="fixed">
      <Real start="2000000.0" min="1000" max="1000000000000.0" unit="N/m"/>
    </ScalarVariable>
    <!-- index 18 -->
    <ScalarVariable name="k_py" valueReference="17" description="pinion support stiffness y [N/m]" causality="parameter" variability="fixed">
      <Real start="2000000.0" min="1000" max="1000000000000.0" unit="N/m"/>
    </ScalarVariable>
    <!-- index 19 -->
    <ScalarVariable name="k_gx" valueReference="18" description="gear support stiffness x [N/m]" causality="parameter" variability="fixed">
      <Real start="2000000.0" min="1000" max="1000000000000.0" unit="N/m"/>
    </ScalarVariable>
    <!-- index 20 -->
    <ScalarVariable name="k_gy" valueReference="19" description="gear support stiffness y [N/m]" causality="parameter" variability="fixed">
      <Real start="2000000.0" min="1000" max="1000000000000.0" unit="N/m"/>
    </ScalarVariable>
    <!-- index 21 -->
    <ScalarVariable name="zeta_support" valueReference="20" description="support damping ratio per direction, c = 2 zeta sqrt(k m) [1]" causality="parameter" variability="fixed">
      <Real start="0.02" min="0" max="0.999" unit="1"/>
    </ScalarVariable>
    <!-- index 22 -->
    <ScalarVariable name="gravity" valueReference="21" description="gravitational acceleration, +y_p and -y_g [m/s^2]" causality="parameter" variability="fixed">
      <Real start="9.81" min="0" max="100" unit="m/s2"/>
    </ScalarVariable>
    <!-- index 23 -->
    <ScalarVariable name="speed_rpm" valueReference="22" description="pinion speed; the gear turns at speed_rpm n_teeth_p / n_teeth_g [rpm]" causality="parameter" variability="tunable">
      <Real start="12000" min="0" max="100000.0" unit="rpm"/>
    </ScalarVariable>
    <!-- index 24 -->
    <ScalarVariable name="n_teeth_p" valueReference="23" description="pinion teeth (speed ratio only) [1]" causality="parameter" variability="fixed">
      <Integer start="47" min="5" max="300"/>
    </ScalarVariable>
    <!-- index 25 -->
    <ScalarVariable name="n_teeth_g" valueReference="24" description="gear teeth (speed ratio only) [1]" causality="parameter" variability="fixed">
      <Integer start="53" min="5" max="300"/>
    </ScalarVariable>
    <!-- index 26 -->
    <ScalarVariable name="n_substeps" valueReference="25" description="RK4 sub-steps per communication step [1]" causality="parameter" variability="tunable">
      <Integer start="4" min="1" max="10000"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
      <Unknown index="11" dependencies=""/>
      <Unknown index="12" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
