# LTLMoP specification exported by playcall 0.1.0.dev0
# playbook: isr-demo (source: examples/isr/playbook.yaml)
# This is a specification definition file for the LTLMoP toolkit.
# Format details are described at the beginning of each section below.


======== SETTINGS ========

Actions: # List of action propositions and their state (enabled = 1, disabled = 0)
SearchArea, 1
SearchPerimeter, 1
TrackTarget, 1
DeliverData, 1
Refuel, 1

CompileOptions:
convexify: False
parser: structured
fastslow: False
decompose: False
use_region_bit_encoding: True
synthesizer: slugs

Customs: # List of custom propositions

RegionFile: # Relative path of region description file
pc_isr_2d_demo.regions

Sensors: # List of sensor propositions and their state (enabled = 1, disabled = 0)
TrackTargetBC, 1
SearchForest, 1
SearchForestPerimeter, 1
Target, 1
DataOut, 1
Fuel, 1
Sensor, 1


======== SPECIFICATION ========

Spec: # Specification in structured English
# Regions: pc_isr_2d_demo.regions must define R_o, R_CS, R_BC, R_F
#   R_o adjacent to R_CS, R_BC, R_F
#   R_CS adjacent to R_o
#   R_BC adjacent to R_o
#   R_F adjacent to R_o
#   R_o polygon (0,0) (20,0) (20,12) (0,12)
#   R_CS polygon (1,1) (4,1) (4,4) (1,4)
#   R_BC polygon (6,1) (10,1) (10,4) (6,4)
#   R_F polygon (13,6) (19,6) (19,11) (13,11)

# Initial conditions
# init:env
Env starts with not TrackTargetBC and not SearchForest and not SearchForestPerimeter and not Target and not DataOut and Fuel and Sensor
# init:sys
Robot starts in R_o with false

# Assumptions about the environment
# mutex:TrackTargetBC
If you are sensing TrackTargetBC then always not SearchForest and not SearchForestPerimeter
# mutex:SearchForest
If you are sensing SearchForest then always not TrackTargetBC and not SearchForestPerimeter
# mutex:SearchForestPerimeter
If you are sensing SearchForestPerimeter then always not TrackTargetBC and not SearchForest
# assumption:1:safety: G ((DataOut & !DeliverData) -> X DataOut)
If you were sensing DataOut and you were not activating DeliverData then always DataOut

# The regions map
# map:R_o
If you were in R_o then always R_o or R_CS or R_BC or R_F
# map:R_CS
If you were in R_CS then always R_CS or R_o
# map:R_BC
If you were in R_BC then always R_BC or R_o
# map:R_F
If you were in R_F then always R_F or R_o
# map:exactly-one: exactly one region at a time, which LTLMoP's region encoding guarantees

# Robot safety
# behavior:SearchArea: play TrackTargetBC; play SearchForest
Do SearchArea if and only if you are in R_BC and TrackTargetBC and Fuel and Sensor and you are not sensing Target or you are in R_F and SearchForest and Fuel and Sensor and you are not sensing DataOut
#   (its initial copy holds by the initial conditions)
# behavior:SearchPerimeter: play SearchForestPerimeter
Do SearchPerimeter if and only if you are in R_F and SearchForestPerimeter and Fuel and Sensor and you are not sensing DataOut
#   (its initial copy holds by the initial conditions)
# behavior:TrackTarget: play TrackTargetBC
Do TrackTarget if and only if you are in R_BC and TrackTargetBC and Fuel and Sensor and Target
#   (its initial copy holds by the initial conditions)
# behavior:DeliverData: play SearchForest; play SearchForestPerimeter
Do DeliverData if and only if you are in R_CS and SearchForest and Fuel and Sensor and DataOut or you are in R_CS and SearchForestPerimeter and Fuel and Sensor and DataOut
#   (its initial copy holds by the initial conditions)
# behavior:Refuel: refuel: Refuel when Fuel failed
Do Refuel if and only if you are in R_CS and you are not sensing Fuel
#   (its initial copy holds by the initial conditions)

# Robot goals
# play:TrackTargetBC:liveness: play TrackTargetBC
If you are sensing TrackTargetBC and Fuel and Sensor then infinitely often do SearchArea or TrackTarget
# play:SearchForest:liveness: play SearchForest
If you are sensing SearchForest and Fuel and Sensor then infinitely often do SearchArea or DeliverData
# play:SearchForestPerimeter:liveness: play SearchForestPerimeter
If you are sensing SearchForestPerimeter and Fuel and Sensor then infinitely often do SearchPerimeter or DeliverData
# contingency:refuel:liveness: refuel: Refuel when Fuel failed
If you are not sensing Fuel then infinitely often do Refuel
