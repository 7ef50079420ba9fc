<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="GcsTypes" guid="{6f1e4c2a-8d3b-4f5e-9a7c-0b1d2e3f4a5b}"
  description="A variable of every FMI 2.0 type (gearcosim tests)" generationTool="gcc (tests)"
  variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="GcsTypes" canHandleVariableCommunicationStepSize="false"
    canGetAndSetFMUstate="true" canSerializeFMUstate="false" canNotUseMemoryManagementFunctions="true"/>
  <TypeDefinitions>
    <SimpleType name="Direction">
      <Enumeration>
        <Item name="up" value="1"/>
        <Item name="down" value="2"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.25"/>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="gain" valueReference="1" causality="parameter" variability="fixed"
      description="gain of y [1]"><Real start="1"/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="u" valueReference="2" causality="input" variability="continuous"
      description="integrated input [1/s]"><Real start="0"/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="y" valueReference="3" causality="output" variability="continuous"
      initial="calculated" description="gain times the integral of u [1]"><Real/></ScalarVariable>
    <!-- 4 --><ScalarVariable name="n0" valueReference="10" causality="parameter" variability="fixed"
      description="counter at the start"><Integer start="0" min="-1000" max="1000"/></ScalarVariable>
    <!-- 5 --><ScalarVariable name="k" valueReference="11" causality="input" variability="discrete"
      description="added to the counter"><Integer start="0"/></ScalarVariable>
    <!-- 6 --><ScalarVariable name="counter" valueReference="12" causality="output" variability="discrete"
      initial="calculated" description="n0 plus or minus one per step"><Integer/></ScalarVariable>
    <!-- 7 --><ScalarVariable name="ksum" valueReference="13" causality="output" variability="discrete"
      initial="calculated" description="counter + k"><Integer/></ScalarVariable>
    <!-- 8 --><ScalarVariable name="direction" valueReference="14" causality="parameter" variability="fixed"
      description="counting direction"><Enumeration declaredType="Direction" start="1"/></ScalarVariable>
    <!-- 9 --><ScalarVariable name="direction_out" valueReference="15" causality="output" variability="discrete"
      initial="calculated" description="the direction"><Enumeration declaredType="Direction"/></ScalarVariable>
    <!-- 10 --><ScalarVariable name="enabled" valueReference="20" causality="parameter" variability="fixed"
      description="count at all"><Boolean start="true"/></ScalarVariable>
    <!-- 11 --><ScalarVariable name="b" valueReference="21" causality="input" variability="discrete"
      description="a switch"><Boolean start="false"/></ScalarVariable>
    <!-- 12 --><ScalarVariable name="even" valueReference="22" causality="output" variability="discrete"
      initial="calculated" description="the counter is even"><Boolean/></ScalarVariable>
    <!-- 13 --><ScalarVariable name="both" valueReference="23" causality="output" variability="discrete"
      initial="calculated" description="b and enabled"><Boolean/></ScalarVariable>
    <!-- 14 --><ScalarVariable name="label" valueReference="30" causality="parameter" variability="fixed"
      description="text before the slash"><String start="none"/></ScalarVariable>
    <!-- 15 --><ScalarVariable name="s" valueReference="31" causality="input" variability="discrete"
      description="text after the slash"><String start=""/></ScalarVariable>
    <!-- 16 --><ScalarVariable name="text" valueReference="32" causality="output" variability="discrete"
      initial="calculated" description="label/s"><String/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="9"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="16"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="3"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="9"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="16"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
