; Scene `person-set` for the recipe `sauteed-broccoli`. Broccoli boiled, then sauteed in butter; the pot already holds water.
; In this scene the operator has put what the recipe needs where it is used (at the stove,
; or on the worktop for mixing), so plans are short.
; A scene is the kitchen before cooking, as a PDDL problem without a goal: the objects
; besides the domain's constants, and the facts that hold (all others are false). The
; robot starts at the stove with both arms free, the tap closed and both burners off;
; the cooktop has a burner under the pot and one under the frying pan (has-burner).
; The recipe's functions give the goals; new target states they name are added as
; objects. Copy this file and edit it to describe another kitchen.
(define (problem sauteed-broccoli-person-set)
  (:domain kitchen)
  (:objects
    broccoli butter - ingredient
    small-bowl - vessel
    spatula - tool
    boiled-water three-minutes melt twenty-seconds - state)
  (:init
    (robot-at stove) (arm-free arm1) (arm-free arm2)
    (has-burner pot) (has-burner frying-pan)
    (in water pot)
    (in butter small-bowl)
    (at small-bowl stove)
    (at broccoli stove)
    (at frying-pan stove)
    (at pot stove)
    (at spatula stove)))
