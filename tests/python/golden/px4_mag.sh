# trical golden mag calibration from cal.json, verdict good, readings in uT
# PX4 applies: mag = S * (raw_gauss - OFF), S = [[XSCALE XODIAG YODIAG] [XODIAG YSCALE ZODIAG] [YODIAG ZODIAG ZSCALE]], then CAL_MAG_ROT / board rotation
# note: CAL_MAG0_ID 396825 (from --device-id): PX4 applies CAL_MAG0_* to the sensor with this device id
# note: instance 0: the parameters are CAL_MAG0_* (--instance 0-3 chooses the slot; PX4 finds the slot whose CAL_MAGn_ID is the sensor's)
param set CAL_MAG0_ID 396825
param set CAL_MAG0_XOFF 0.125
param set CAL_MAG0_YOFF -0.310000002
param set CAL_MAG0_ZOFF 0.0724999979
param set CAL_MAG0_XSCALE 0.989125013
param set CAL_MAG0_YSCALE 1.02289999
param set CAL_MAG0_ZSCALE 0.955349982
param set CAL_MAG0_XODIAG 0.0193000007
param set CAL_MAG0_YODIAG -0.00965000037
param set CAL_MAG0_ZODIAG 0.0144750001
