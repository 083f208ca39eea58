# The nozzle-dam install, planned by dampath 0.1.0 (`dampath plan`) and
# verified at the job's rate with both methods (plan.json, report.md). Do not edit by
# hand: regenerate it from its plan. Inputs (SHA-256, first 16 hex digits):
#   ../../plans/westinghouse_51.yaml: 41d325e9f7c10d21
#   ../../plants/westinghouse_51.yaml: 9662e7de83ef29c4
#   ../../ik.yaml: ea7476d9f0585204
robot: kaerot
scene: ../../plants/westinghouse_51.yaml
ik: ../../ik.yaml
rate_hz: 1000.0
start:
  seed: [0.010046166, 0.479531125, 1.574667106, -1.141442934, -1.570796326, -1.508061981, -1.704746276, 3.141592653]
  k_h: 10.0
  settle_time: 15.0
  dt: 0.01
  tolerance: 1.0e-06
segments:
  side_1:
    payload: payload_side_1.yaml
    frame: nozzle
    xyz: [0.125087395, 0.033517066, 0.303]
    rpy: [1.570796327, 0.0, 1.832595715]
  side_2:
    payload: payload_side_2.yaml
    frame: nozzle
    xyz: [-0.125087395, -0.033517066, 0.303]
    rpy: [1.570796327, 0.0, -1.308996939]
  centre:
    payload: payload_centre.yaml
    frame: nozzle
    xyz: [-0.0, -0.0, 0.303]
    rpy: [1.570796327, 0.0, -1.308996939]
stages:
- name: side_1 take and pull out
  segment: side_1
  holds: side_1
  seated: []
  touches: null
  safety_distance: 0.02
  path:
  - time: 0.0
    frame: manway
    xyz: [0.044491134, -0.035383823, -0.195420333]
    rpy: [-1.114810097, 1.569172581, 2.02681033]
  - time: 2.0
    frame: manway
    xyz: [0.044491134, -0.035383823, -0.645420333]
    rpy: [-1.114810097, 1.569172581, 2.02681033]
  transfer: null
  via: null
- name: side_1 carry
  segment: side_1
  holds: side_1
  seated: []
  touches: null
  safety_distance: 0.02
  path:
  - time: 0.0
    frame: manway
    xyz: [0.044491134, -0.035383823, -0.645420333]
    rpy: [-1.114810097, 1.569172581, 2.02681033]
  - time: 4.0
    frame: nozzle
    xyz: [0.15638454, 0.27616644, -0.125]
    rpy: [0.0, -0.0, 1.832595715]
  - time: 6.0
    frame: nozzle
    xyz: [0.15638454, 0.27616644, 0.125]
    rpy: [0.0, -0.0, 1.832595715]
  transfer: null
  via: null
- name: side_1 insert
  segment: side_1
  holds: side_1
  seated: []
  touches: null
  safety_distance: 0.001
  path:
  - time: 0.0
    frame: nozzle
    xyz: [0.15638454, 0.27616644, 0.125]
    rpy: [0.0, -0.0, 1.832595715]
  - time: 3.0
    frame: nozzle
    xyz: [0.15638454, 0.27616644, 0.258]
    rpy: [0.0, -0.0, 1.832595715]
  transfer: null
  via: null
- name: side_1 release and withdraw
  segment: side_1
  holds: null
  seated: [side_1]
  touches: side_1
  safety_distance: 0.001
  path:
  - time: 0.0
    frame: nozzle
    xyz: [0.15638454, 0.27616644, 0.258]
    rpy: [0.0, -0.0, 1.832595715]
  - time: 3.0
    frame: nozzle
    xyz: [0.15638454, 0.27616644, 0.125]
    rpy: [0.0, -0.0, 1.832595715]
  transfer: null
  via: null
- name: side_1 return
  segment: side_1
  holds: null
  seated: [side_1]
  touches: null
  safety_distance: 0.02
  path: null
  transfer: [1.0e-09, 0.349184074, -0.113951836, 1.525093598, 0.958501448, -0.692396897, -1.144802253, 0.018547049]
  via:
  - [0.058062866, -1.035442691, 1.668449624, -1.592912392, -1.121289646, -1.287714192, -0.895782154, 2.082572112]
  - [0.040592891, -1.280340058, 1.739677264, -2.08161071, -0.003779605, -1.23230696, -0.494774314, 1.610914532]
  - [0.050147705, -1.353158463, 1.708575465, -1.861015843, 0.738675059, -0.7861618, -0.465327628, 1.261778886]
  - [0.068661035, -1.388883923, 1.644310097, -1.409800421, 1.48741368, -0.164518031, -0.53504731, 0.894680268]
  - [0.081677546, -0.799865121, 0.778836716, 0.246348328, 1.351206739, -0.58425586, -1.000941731, 0.838513796]
  - [0.170208523, -0.602029196, 0.035804301, 1.253922039, 1.065291414, -1.679730623, -0.743959916, 0.535167464]
  - [0.103403811, -0.01877801, 0.665054896, 1.607394003, 1.052165411, -1.533824553, -1.020353908, 1.212274431]
- name: side_2 take and pull out
  segment: side_2
  holds: side_2
  seated: [side_1]
  touches: null
  safety_distance: 0.02
  path:
  - time: 0.0
    frame: manway
    xyz: [-0.009072455, -0.057187916, -0.192653152]
    rpy: [-2.022541508, 1.570789975, 0.071831576]
  - time: 2.0
    frame: manway
    xyz: [-0.009072455, -0.057187916, -0.642653152]
    rpy: [-2.022541508, 1.570789975, 0.071831576]
  transfer: null
  via: null
- name: side_2 carry
  segment: side_2
  holds: side_2
  seated: [side_1]
  touches: null
  safety_distance: 0.02
  path:
  - time: 0.0
    frame: manway
    xyz: [-0.009072455, -0.057187916, -0.642653152]
    rpy: [-2.022541508, 1.570789975, 0.071831576]
  - time: 4.0
    frame: nozzle
    xyz: [-0.15638454, -0.27616644, -0.325]
    rpy: [0.0, 0.0, -1.308996939]
  - time: 6.0
    frame: nozzle
    xyz: [-0.15638454, -0.27616644, 0.125]
    rpy: [0.0, 0.0, -1.308996939]
  transfer: null
  via: null
- name: side_2 insert
  segment: side_2
  holds: side_2
  seated: [side_1]
  touches: null
  safety_distance: 0.001
  path:
  - time: 0.0
    frame: nozzle
    xyz: [-0.15638454, -0.27616644, 0.125]
    rpy: [0.0, 0.0, -1.308996939]
  - time: 3.0
    frame: nozzle
    xyz: [-0.15638454, -0.27616644, 0.258]
    rpy: [0.0, 0.0, -1.308996939]
  transfer: null
  via: null
- name: side_2 release and withdraw
  segment: side_2
  holds: null
  seated: [side_1, side_2]
  touches: side_2
  safety_distance: 0.001
  path:
  - time: 0.0
    frame: nozzle
    xyz: [-0.15638454, -0.27616644, 0.258]
    rpy: [0.0, 0.0, -1.308996939]
  - time: 3.0
    frame: nozzle
    xyz: [-0.15638454, -0.27616644, 0.125]
    rpy: [0.0, 0.0, -1.308996939]
  transfer: null
  via: null
- name: side_2 return
  segment: side_2
  holds: null
  seated: [side_1, side_2]
  touches: null
  safety_distance: 0.02
  path: null
  transfer: [0.147629796, 0.313987603, -0.344237795, 1.667560388, 1.150808157, -0.745195331, -1.050866624, 0.07618745]
  via:
  - [0.121506014, -1.105441252, 0.51779065, 1.586327465, 0.711316983, -1.587301976, -1.85277313, 2.216639946]
  - [0.109409899, 0.231065318, 0.082567437, 1.664918727, 0.834397166, -1.338041605, -1.747229625, 1.11235878]
  - [0.130438029, 0.438382629, -0.219923714, 1.675796429, 1.034968467, -0.96002651, -1.325426028, 0.372332916]
- name: centre take and pull out
  segment: centre
  holds: centre
  seated: [side_1, side_2]
  touches: null
  safety_distance: 0.02
  path:
  - time: 0.0
    frame: manway
    xyz: [0.022498477, -0.038983881, -0.23705787]
    rpy: [-1.461209974, 1.570793584, 0.633166977]
  - time: 2.0
    frame: manway
    xyz: [0.022498477, -0.038983881, -0.68705787]
    rpy: [-1.461209974, 1.570793584, 0.633166977]
  transfer: null
  via: null
- name: centre carry
  segment: centre
  holds: centre
  seated: [side_1, side_2]
  touches: null
  safety_distance: 0.02
  path:
  - time: 0.0
    frame: manway
    xyz: [0.022498477, -0.038983881, -0.68705787]
    rpy: [-1.461209974, 1.570793584, 0.633166977]
  - time: 4.0
    frame: nozzle
    xyz: [0.064316533, -0.240032568, -0.225]
    rpy: [0.0, 0.0, -1.308996939]
  - time: 6.0
    frame: nozzle
    xyz: [0.064316533, -0.240032568, 0.125]
    rpy: [0.0, 0.0, -1.308996939]
  transfer: null
  via: null
- name: centre insert
  segment: centre
  holds: centre
  seated: [side_1, side_2]
  touches: null
  safety_distance: 0.001
  path:
  - time: 0.0
    frame: nozzle
    xyz: [0.064316533, -0.240032568, 0.125]
    rpy: [0.0, 0.0, -1.308996939]
  - time: 3.0
    frame: nozzle
    xyz: [0.064316533, -0.240032568, 0.258]
    rpy: [0.0, 0.0, -1.308996939]
  transfer: null
  via: null
- name: centre release and withdraw
  segment: centre
  holds: null
  seated: [side_1, side_2, centre]
  touches: centre
  safety_distance: 0.001
  path:
  - time: 0.0
    frame: nozzle
    xyz: [0.064316533, -0.240032568, 0.258]
    rpy: [0.0, 0.0, -1.308996939]
  - time: 3.0
    frame: nozzle
    xyz: [0.064316533, -0.240032568, 0.125]
    rpy: [0.0, 0.0, -1.308996939]
  transfer: null
  via: null
- name: centre return
  segment: centre
  holds: null
  seated: [side_1, side_2, centre]
  touches: null
  safety_distance: 0.02
  path: null
  transfer: [0.147629796, 0.313987603, -0.344237795, 1.667560388, 1.150808157, -0.745195331, -1.050866624, 0.07618745]
  via:
  - [0.206863345, -0.469250499, 0.46057025, 1.851713637, 0.613757141, -1.916514626, -1.153838817, 1.466943874]
  - [0.136574882, 0.498850856, -0.185500861, 1.70556311, 0.99389642, -1.053107398, -1.311512462, 0.386959505]
tolerances: {position: 0.001, orientation: 0.0017453292519943296}
transfer: {velocity_scale: 0.5, acceleration: 1.0, jerk: 5.0, weight: 10.0, margin: 0.01, revolute_margin: 0.0, prismatic_margin: 0.0,
  seed: 0, checks: 100000}
