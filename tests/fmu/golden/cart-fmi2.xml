<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Cart" guid="{token}" description="doc" generationTool="dcml" variableNamingConvention="flat" numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="Cart" canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="true">
    <SourceFiles><File name="Cart.c"/><File name="dcml_fmi2.c"/></SourceFiles>
  </ModelExchange>
  <CoSimulation modelIdentifier="Cart" canGetAndSetFMUstate="false" canSerializeFMUstate="false" providesDirectionalDerivative="true" canHandleVariableCommunicationStepSize="true">
    <SourceFiles><File name="Cart.c"/><File name="dcml_fmi2.c"/></SourceFiles>
  </CoSimulation>
  <LogCategories>
    <Category name="logStatusError" description="a call refused: a value out of its limits, an integrator failure, an unsupported call"/>
    <Category name="logEvents" description="debug messages (fmiSetDebugLogging)"/>
  </LogCategories>
  <DefaultExperiment startTime="0"/>
  <ModelVariables>
    <!-- index 1 -->
    <ScalarVariable name="x" valueReference="1" description="position [m] (continuous state)" causality="output" variability="continuous" initial="exact">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 2 -->
    <ScalarVariable name="theta" valueReference="2" description="heading [rad] (continuous state, periodic in [-3.141592653589793, 3.141592653589793): integrated unwrapped; theta.wrapped is its wrapped value)" causality="output" variability="continuous" initial="exact">
      <Real start="0.0"/>
    </ScalarVariable>
    <!-- index 3 -->
    <ScalarVariable name="z" valueReference="3" description="height (algebraic: computed from the states)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 4 -->
    <ScalarVariable name="der(x)" valueReference="4" description="d(x)/dt, the model's f" causality="local" variability="continuous" initial="calculated">
      <Real derivative="1"/>
    </ScalarVariable>
    <!-- index 5 -->
    <ScalarVariable name="der(theta)" valueReference="5" description="d(theta)/dt, the model's f" causality="local" variability="continuous" initial="calculated">
      <Real derivative="2"/>
    </ScalarVariable>
    <!-- index 6 -->
    <ScalarVariable name="theta.wrapped" valueReference="8" description="theta wrapped into [-3.141592653589793, 3.141592653589793)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- index 7 -->
    <ScalarVariable name="f" valueReference="10" description="push [N]" causality="input" variability="continuous">
      <Real start="0.0" min="-2.0" max="2.0"/>
    </ScalarVariable>
    <!-- index 8 -->
    <ScalarVariable name="m" valueReference="11" description="mass [kg]" causality="parameter" variability="tunable" initial="exact">
      <Real start="1.5" min="0.1" max="10.0"/>
    </ScalarVariable>
    <!-- index 9 -->
    <ScalarVariable name="k" valueReference="12" causality="parameter" variability="tunable" initial="exact">
      <Real start="2.0"/>
    </ScalarVariable>
    <!-- index 10 -->
    <ScalarVariable name="cs.solver" valueReference="13" description="Co-Simulation's integrator: 1 Dormand-Prince 5(4) with step control (dcml's native runtime), 2 fixed-step RK4; the actions are held over each communication step" causality="parameter" variability="fixed" initial="exact">
      <Integer start="1" min="1" max="2"/>
    </ScalarVariable>
    <!-- index 11 -->
    <ScalarVariable name="cs.rtol" valueReference="14" description="Co-Simulation with cs.solver = 1: the relative tolerance, unless the importer gives one (fmi3EnterInitializationMode, fmi2SetupExperiment)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1e-08"/>
    </ScalarVariable>
    <!-- index 12 -->
    <ScalarVariable name="cs.atol" valueReference="15" description="Co-Simulation with cs.solver = 1: the absolute tolerance" causality="parameter" variability="fixed" initial="exact">
      <Real start="1e-10"/>
    </ScalarVariable>
    <!-- index 13 -->
    <ScalarVariable name="cs.step" valueReference="16" description="Co-Simulation with cs.solver = 2: the largest RK4 step (0: one step per communication step)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies="1"/>
      <Unknown index="2" dependencies="2"/>
      <Unknown index="3" dependencies="1"/>
      <Unknown index="6" dependencies="2"/>
    </Outputs>
    <Derivatives>
      <Unknown index="4" dependencies="7"/>
      <Unknown index="5" dependencies="1"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="3"/>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
