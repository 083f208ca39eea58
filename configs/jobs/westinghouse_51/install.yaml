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
  safety_distance: 0.02
  path: null
  transfer: [1.0e-09, 0.349184074, -0.113951836, 1.525093598, 0.958501448, -0.692396897, -1.144802253, 0.018547049]
  via:
  - [0.053868175, -1.070592774, 1.67344854, -1.578141936, -0.854022791, -1.206028297, -0.801551355, 1.953593067]
  - [0.085803474, -1.209247045, 1.661878106, -1.907395215, -0.380733189, -1.012983519, -1.056197835, 1.826691623]
  - [0.074983396, -1.314675857, 1.682377648, -1.95232555, 0.308623745, -0.845518755, -0.811971913, 1.504203483]
  - [0.07359393, -1.330984569, 1.67401154, -1.833094763, 0.567686496, -0.695855176, -0.751112173, 1.370248522]
  - [0.071407276, -1.276194939, 1.45791587, -1.047831061, 1.449343084, -0.249275268, -0.650481927, 0.898209881]
  - [0.081848308, -0.847758584, 0.749256869, 0.328353433, 1.304601096, -0.571516896, -1.089357002, 0.911629244]
  - [0.092280965, -0.961565765, 0.566837357, 1.18202272, 0.944217056, -0.763504444, -1.637086002, 1.503608325]
  - [0.101999238, -0.472662156, 0.588223813, 1.612740179, 0.922235081, -1.241518506, -1.421394347, 1.492604184]
- name: side_2 take and pull out
  segment: side_2
  holds: side_2
  seated: [side_1]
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
  safety_distance: 0.02
  path: null
  transfer: [0.147629796, 0.313987603, -0.344237795, 1.667560388, 1.150808157, -0.745195331, -1.050866624, 0.07618745]
  via:
  - [0.206863345, -0.469250499, 0.46057025, 1.851713637, 0.613757141, -1.916514626, -1.153838817, 1.466943874]
  - [0.136574882, 0.498850856, -0.185500861, 1.70556311, 0.99389642, -1.053107398, -1.311512462, 0.386959505]
tolerances: {position: 0.001, orientation: 0.0017453292519943296}
transfer: {velocity_scale: 0.5, acceleration: 1.0, jerk: 5.0, weight: 10.0, margin: 0.01, revolute_margin: 0.0, prismatic_margin: 0.0,
  seed: 0, checks: 100000}
