<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Cart" instantiationToken="{token}" description="doc" generationTool="dcml" variableNamingConvention="flat">
  <ModelExchange modelIdentifier="Cart" canGetAndSetFMUState="false" canSerializeFMUState="false" providesDirectionalDerivatives="true" needsCompletedIntegratorStep="false"/>
  <CoSimulation modelIdentifier="Cart" canGetAndSetFMUState="false" canSerializeFMUState="false" providesDirectionalDerivatives="true" canHandleVariableCommunicationStepSize="true" hasEventMode="false"/>
  <LogCategories>
    <Category name="logStatusError" description="a call refused: a value out of its limits, an integrator failure, an unsupported call"/>
    <Category name="logEvents" description="debug messages (fmiSetDebugLogging)"/>
  </LogCategories>
  <DefaultExperiment startTime="0"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" description="time (the model's t)" causality="independent" variability="continuous"/>
    <Float64 name="x" valueReference="1" description="position [m] (continuous state)" causality="output" variability="continuous" initial="exact" start="0.0"/>
    <Float64 name="theta" valueReference="2" description="heading [rad] (continuous state, periodic in [-3.141592653589793, 3.141592653589793): integrated unwrapped; theta.wrapped is its wrapped value)" causality="output" variability="continuous" initial="exact" start="0.0"/>
    <Float64 name="z" valueReference="3" description="height (algebraic: computed from the states)" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="der(x)" valueReference="4" description="d(x)/dt, the model's f" causality="local" variability="continuous" initial="calculated" derivative="1"/>
    <Float64 name="der(theta)" valueReference="5" description="d(theta)/dt, the model's f" causality="local" variability="continuous" initial="calculated" derivative="2"/>
    <Float64 name="theta.wrapped" valueReference="8" description="theta wrapped into [-3.141592653589793, 3.141592653589793)" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="f" valueReference="10" description="push [N]" causality="input" variability="continuous" start="0.0" min="-2.0" max="2.0"/>
    <Float64 name="m" valueReference="11" description="mass [kg]" causality="parameter" variability="tunable" initial="exact" start="1.5" min="0.1" max="10.0"/>
    <Float64 name="k" valueReference="12" causality="parameter" variability="tunable" initial="exact" start="2.0"/>
    <Int32 name="cs.solver" valueReference="13" description="Co-Simulation's integrator: 1 Dormand-Prince 5(4) with step control (dcml's native runtime), 2 fixed-step RK4; the actions are held over each communication step" causality="parameter" variability="fixed" initial="exact" start="1" min="1" max="2"/>
    <Float64 name="cs.rtol" valueReference="14" description="Co-Simulation with cs.solver = 1: the relative tolerance, unless the importer gives one (fmi3EnterInitializationMode, fmi2SetupExperiment)" causality="parameter" variability="fixed" initial="exact" start="1e-08"/>
    <Float64 name="cs.atol" valueReference="15" description="Co-Simulation with cs.solver = 1: the absolute tolerance" causality="parameter" variability="fixed" initial="exact" start="1e-10"/>
    <Float64 name="cs.step" valueReference="16" description="Co-Simulation with cs.solver = 2: the largest RK4 step (0: one step per communication step)" causality="parameter" variability="fixed" initial="exact" start="0.0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies="1"/>
    <Output valueReference="2" dependencies="2"/>
    <Output valueReference="3" dependencies="1"/>
    <Output valueReference="8" dependencies="2"/>
    <ContinuousStateDerivative valueReference="4" dependencies="10"/>
    <ContinuousStateDerivative valueReference="5" dependencies="1"/>
    <InitialUnknown valueReference="3"/>
    <InitialUnknown valueReference="4"/>
    <InitialUnknown valueReference="5"/>
    <InitialUnknown valueReference="8"/>
  </ModelStructure>
</fmiModelDescription>
