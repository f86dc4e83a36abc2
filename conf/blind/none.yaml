# @package model
# The paper's literal inputs: the model sees the ego's speed, acceleration and yaw rate (the recipe
# of the runs archived in results/paper_recipe/).
blind: null
