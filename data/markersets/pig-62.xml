<?xml version="1.0" encoding="UTF-8"?>
<OpenSimDocument Version="40000">
  <MarkerSet name="pig-62">
    <objects>
      <Marker name="LFHD">
        <socket_parent_frame>/bodyset/head</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RFHD">
        <socket_parent_frame>/bodyset/head</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="LBHD">
        <socket_parent_frame>/bodyset/head</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RBHD">
        <socket_parent_frame>/bodyset/head</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="C7">
        <socket_parent_frame>/bodyset/torso</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="T10">
        <socket_parent_frame>/bodyset/torso</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="CLAV">
        <socket_parent_frame>/bodyset/torso</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="STRN">
        <socket_parent_frame>/bodyset/torso</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RBAK">
        <socket_parent_frame>/bodyset/torso</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="LSHO">
        <socket_parent_frame>/bodyset/torso</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="LUPA">
        <socket_parent_frame>/bodyset/humerus_l</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="LELB">
        <socket_parent_frame>/bodyset/humerus_l</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="LFRM">
        <socket_parent_frame>/bodyset/radius_l</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="LWRA">
        <socket_parent_frame>/bodyset/radius_l</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="LWRB">
        <socket_parent_frame>/bodyset/ulna_l</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="LFIN">
        <socket_parent_frame>/bodyset/hand_l</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RSHO">
        <socket_parent_frame>/bodyset/torso</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RUPA">
        <socket_parent_frame>/bodyset/humerus_r</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RELB">
        <socket_parent_frame>/bodyset/humerus_r</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RFRM">
        <socket_parent_frame>/bodyset/radius_r</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RWRA">
        <socket_parent_frame>/bodyset/radius_r</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RWRB">
        <socket_parent_frame>/bodyset/ulna_r</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RFIN">
        <socket_parent_frame>/bodyset/hand_r</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="LASI">
        <socket_parent_frame>/bodyset/pelvis</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RASI">
        <socket_parent_frame>/bodyset/pelvis</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="LPSI">
        <socket_parent_frame>/bodyset/pelvis</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RPSI">
        <socket_parent_frame>/bodyset/pelvis</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="LTHI">
        <socket_parent_frame>/bodyset/femur_l</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="LKNE">
        <socket_parent_frame>/bodyset/femur_l</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="LTIB">
        <socket_parent_frame>/bodyset/tibia_l</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="LANK">
        <socket_parent_frame>/bodyset/tibia_l</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="LHEE">
        <socket_parent_frame>/bodyset/calcn_l</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="LTOE">
        <socket_parent_frame>/bodyset/toes_l</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RTHI">
        <socket_parent_frame>/bodyset/femur_r</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RKNE">
        <socket_parent_frame>/bodyset/femur_r</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RTIB">
        <socket_parent_frame>/bodyset/tibia_r</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RANK">
        <socket_parent_frame>/bodyset/tibia_r</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RHEE">
        <socket_parent_frame>/bodyset/calcn_r</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RTOE">
        <socket_parent_frame>/bodyset/toes_r</socket_parent_frame>
        <location>0.0000 0.0000 0.0000</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="LKNM">
        <socket_parent_frame>/bodyset/femur_l</socket_parent_frame>
        <location>0.0000 -0.4040 0.0500</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="LMED">
        <socket_parent_frame>/bodyset/tibia_l</socket_parent_frame>
        <location>0.0060 -0.3888 0.0380</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="LTH1">
        <socket_parent_frame>/bodyset/femur_l</socket_parent_frame>
        <location>0.0600 -0.1500 -0.0700</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="LTH2">
        <socket_parent_frame>/bodyset/femur_l</socket_parent_frame>
        <location>0.0600 -0.2700 -0.0750</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="LTH3">
        <socket_parent_frame>/bodyset/femur_l</socket_parent_frame>
        <location>0.0000 -0.2100 -0.0850</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="LSK1">
        <socket_parent_frame>/bodyset/tibia_l</socket_parent_frame>
        <location>0.0500 -0.1200 -0.0550</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="LSK2">
        <socket_parent_frame>/bodyset/tibia_l</socket_parent_frame>
        <location>0.0500 -0.2600 -0.0500</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="LSK3">
        <socket_parent_frame>/bodyset/tibia_l</socket_parent_frame>
        <location>0.0000 -0.1900 -0.0600</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="LMT5">
        <socket_parent_frame>/bodyset/calcn_l</socket_parent_frame>
        <location>0.1400 0.0050 -0.0450</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="LMT1">
        <socket_parent_frame>/bodyset/calcn_l</socket_parent_frame>
        <location>0.1650 0.0050 0.0300</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="LELM">
        <socket_parent_frame>/bodyset/humerus_l</socket_parent_frame>
        <location>0.0000 -0.2860 0.0450</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RKNM">
        <socket_parent_frame>/bodyset/femur_r</socket_parent_frame>
        <location>0.0000 -0.4040 -0.0500</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RMED">
        <socket_parent_frame>/bodyset/tibia_r</socket_parent_frame>
        <location>0.0060 -0.3888 -0.0380</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RTH1">
        <socket_parent_frame>/bodyset/femur_r</socket_parent_frame>
        <location>0.0600 -0.1500 0.0700</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RTH2">
        <socket_parent_frame>/bodyset/femur_r</socket_parent_frame>
        <location>0.0600 -0.2700 0.0750</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RTH3">
        <socket_parent_frame>/bodyset/femur_r</socket_parent_frame>
        <location>0.0000 -0.2100 0.0850</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RSK1">
        <socket_parent_frame>/bodyset/tibia_r</socket_parent_frame>
        <location>0.0500 -0.1200 0.0550</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RSK2">
        <socket_parent_frame>/bodyset/tibia_r</socket_parent_frame>
        <location>0.0500 -0.2600 0.0500</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RSK3">
        <socket_parent_frame>/bodyset/tibia_r</socket_parent_frame>
        <location>0.0000 -0.1900 0.0600</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RMT5">
        <socket_parent_frame>/bodyset/calcn_r</socket_parent_frame>
        <location>0.1400 0.0050 0.0450</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RMT1">
        <socket_parent_frame>/bodyset/calcn_r</socket_parent_frame>
        <location>0.1650 0.0050 -0.0300</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="RELM">
        <socket_parent_frame>/bodyset/humerus_r</socket_parent_frame>
        <location>0.0000 -0.2860 -0.0450</location>
        <fixed>false</fixed>
      </Marker>
      <Marker name="SACR">
        <socket_parent_frame>/bodyset/pelvis</socket_parent_frame>
        <location>-0.1800 0.0400 0.0000</location>
        <fixed>false</fixed>
      </Marker>
    </objects>
  </MarkerSet>
</OpenSimDocument>
