# The same closure between the frames of the two fixed joints (not the dummy links), type
# in capitals, as some files of the collection write it.
closed_loop:
  [
    ["closedloop1_B_frame", "closedloop1_A_frame"],
  ]
type: ["3D"]
name_mot: ["crank"]
