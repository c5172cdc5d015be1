<?xml version="1.0" encoding="UTF-8"?>
<fmiTerminalsAndIcons fmiVersion="3.0">
  <Terminals>
    <Terminal name="pressure" matchingRule="bus" description="Cushion pressure (bar)">
      <TerminalMemberVariable variableName="pressure" memberName="pressure" variableKind="signal"/>
    </Terminal>
    <Terminal name="position" matchingRule="bus" description="Piston position (m)">
      <TerminalMemberVariable variableName="position" memberName="position" variableKind="signal"/>
    </Terminal>
    <Terminal name="pump_speed" matchingRule="bus" description="Actual pump speed (rpm)">
      <TerminalMemberVariable variableName="pump_speed" memberName="pump_speed" variableKind="signal"/>
    </Terminal>
    <Terminal name="pump_speed_cmd" matchingRule="bus" description="Pump speed command (rpm)">
      <TerminalMemberVariable variableName="pump_speed_cmd" memberName="pump_speed_cmd" variableKind="signal"/>
    </Terminal>
    <Terminal name="slide_velocity" matchingRule="bus" description="Slide velocity, downward positive (m/s)">
      <TerminalMemberVariable variableName="slide_velocity" memberName="slide_velocity" variableKind="signal"/>
    </Terminal>
    <Terminal name="press_position" matchingRule="bus" description="Press slide position in the cushion frame (m)">
      <TerminalMemberVariable variableName="press_position" memberName="press_position" variableKind="signal"/>
    </Terminal>
    <Terminal name="slide_position" matchingRule="bus" description="Slide position in the cushion frame (m)">
      <TerminalMemberVariable variableName="slide_position" memberName="slide_position" variableKind="signal"/>
    </Terminal>
  </Terminals>
</fmiTerminalsAndIcons>
