"""The paper's Tables II-III, Sec. 3.2 and 4.3 claims and Figs. 2, 4-7 reproduced, its own numbers drawn beside ours."""
