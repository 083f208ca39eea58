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
  seed: [0.034398734, 0.47953113, 1.590016271, -1.211589226, -1.515999245, -1.508061993, -1.704746265, 3.141592653]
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
    xyz: [0.04447031, -0.035384889, -0.195573424]
    rpy: [-1.114792991, 1.569172618, 2.026827432]
  - time: 2.0
    frame: manway
    xyz: [0.04447031, -0.035384889, -0.645573424]
    rpy: [-1.114792991, 1.569172618, 2.026827432]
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
    xyz: [0.04447031, -0.035384889, -0.645573424]
    rpy: [-1.114792991, 1.569172618, 2.026827432]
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
  - [0.053868175, -1.070592771, 1.673448542, -1.578141938, -0.854022788, -1.206028306, -0.801551352, 1.953593073]
  - [0.085803474, -1.209247043, 1.661878107, -1.907395216, -0.380733188, -1.012983524, -1.056197833, 1.826691626]
  - [0.074983396, -1.314675856, 1.682377649, -1.95232555, 0.308623746, -0.845518757, -0.811971913, 1.504203485]
  - [0.07359393, -1.330984568, 1.67401154, -1.833094763, 0.567686496, -0.695855177, -0.751112172, 1.370248523]
  - [0.071407276, -1.276194939, 1.45791587, -1.047831062, 1.449343084, -0.249275268, -0.650481927, 0.898209881]
  - [0.081848308, -0.847758584, 0.749256869, 0.328353432, 1.304601096, -0.571516896, -1.089357002, 0.911629243]
  - [0.092280965, -0.961565765, 0.566837357, 1.18202272, 0.944217056, -0.763504443, -1.637086002, 1.503608325]
  - [0.101999238, -0.472662156, 0.588223813, 1.612740179, 0.922235081, -1.241518505, -1.421394347, 1.492604184]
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
  transfer: [0.147629781, 0.3139876, -0.344237777, 1.667560374, 1.150807973, -0.745195279, -1.050866759, 0.076187327]
  via:
  - [0.121506015, -1.105441254, 0.51779065, 1.586327466, 0.711316982, -1.587301978, -1.852773125, 2.216639944]
  - [0.109409893, 0.231065319, 0.082567449, 1.664918723, 0.834397092, -1.338041593, -1.747229684, 1.112358742]
  - [0.130438016, 0.438382628, -0.219923697, 1.675796418, 1.034968319, -0.960026473, -1.325426139, 0.372332824]
- name: centre take and pull out
  segment: centre
  holds: centre
  seated: [side_1, side_2]
  safety_distance: 0.02
  path:
  - time: 0.0
    frame: manway
    xyz: [0.022498481, -0.038983897, -0.237057798]
    rpy: [-1.459850482, 1.570793595, 0.634526483]
  - time: 2.0
    frame: manway
    xyz: [0.022498481, -0.038983897, -0.687057798]
    rpy: [-1.459850482, 1.570793595, 0.634526483]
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
    xyz: [0.022498481, -0.038983897, -0.687057798]
    rpy: [-1.459850482, 1.570793595, 0.634526483]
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
  transfer: [0.147629781, 0.3139876, -0.344237777, 1.667560374, 1.150807973, -0.745195279, -1.050866759, 0.076187327]
  via:
  - [0.206863343, -0.469250493, 0.460570253, 1.851713636, 0.613757122, -1.916514626, -1.153838836, 1.466943868]
  - [0.136574871, 0.498850855, -0.185500845, 1.7055631, 0.993896281, -1.053107365, -1.311512565, 0.386959419]
tolerances: {position: 0.001, orientation: 0.0017453292519943296}
transfer: {velocity_scale: 0.5, acceleration: 1.0, jerk: 5.0, weight: 10.0, margin: 0.01, revolute_margin: 0.0, prismatic_margin: 0.0,
  seed: 0, checks: 100000}
